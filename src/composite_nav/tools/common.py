"""Shared command-line plumbing: one-line errors, atomic outputs, small parsers."""

import argparse
import contextlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Optional, Tuple

import yaml

from .errors import OutputError, ToolError, UsageError


class ToolArgumentParser(argparse.ArgumentParser):
    """argparse parser whose errors are a single line on stderr and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(2)


def make_parser(prog: str, description: str) -> ToolArgumentParser:
    return ToolArgumentParser(
        prog=prog, description=description,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)


def run_main(prog: str, body: Callable[[], int]) -> int:
    """Run ``body``; a :class:`ToolError` becomes one stderr line and its exit code."""
    try:
        return body()
    except ToolError as exc:
        msg = " ".join(str(exc).split())  # guarantee one line
        sys.stderr.write(f"{prog}: error: {msg}\n")
        return exc.exit_code
    except KeyboardInterrupt:
        sys.stderr.write(f"{prog}: interrupted\n")
        return 130


class AtomicOutputs:
    """Collect outputs as temporary files; rename them all into place on success.

    Use as a context manager: ``tmp = outs.path(final)`` returns a temporary path in
    the final file's folder.  If the block raises, every temporary file is removed
    and no final file is touched, so a failed run leaves nothing half-written.
    """

    def __init__(self) -> None:
        self._pending: List[Tuple[Path, Path]] = []

    def path(self, final: "os.PathLike[str] | str") -> Path:
        final = Path(final)
        folder = final.parent if str(final.parent) else Path(".")
        if not folder.is_dir():
            raise OutputError(f"output folder does not exist: {folder}")
        fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=folder)
        os.close(fd)
        os.unlink(tmp)  # some writers (rosbags) refuse to overwrite an existing file
        self._pending.append((Path(tmp), final))
        return Path(tmp)

    def __enter__(self) -> "AtomicOutputs":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            for tmp, final in self._pending:
                os.replace(tmp, final)
        else:
            for tmp, _ in self._pending:
                with contextlib.suppress(FileNotFoundError):
                    tmp.unlink()
        self._pending.clear()
        return False


def write_yaml(path: "os.PathLike[str] | str", data: Dict, header: str = "") -> None:
    """Write ``data`` as block-style YAML (atomically)."""
    with AtomicOutputs() as outs:
        tmp = outs.path(path)
        with open(tmp, "w") as f:
            if header:
                for line in header.splitlines():
                    f.write(f"# {line}\n")
            yaml.safe_dump(data, f, default_flow_style=None, sort_keys=False)


def write_png(path: "os.PathLike[str] | str", image) -> None:
    """Encode as PNG and write to ``path`` (any name: the temp names of AtomicOutputs)."""
    import cv2
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise OutputError(f"cannot encode an image for {path}")
    with open(path, "wb") as f:
        f.write(buf.tobytes())


def parse_int_pair(text: str, name: str = "value") -> Tuple[int, int]:
    """``'9x6'`` -> (9, 6)."""
    try:
        a, b = text.lower().split("x")
        pair = int(a), int(b)
    except ValueError:
        raise UsageError(f"{name} must look like 9x6, got {text!r}") from None
    if min(pair) < 1:
        raise UsageError(f"{name} must be positive, got {text!r}")
    return pair


def parse_floats(text: str, count: Optional[int] = None, name: str = "value") -> List[float]:
    """``'1,2.5,-3'`` -> [1.0, 2.5, -3.0], optionally checking the count."""
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if count is not None and len(vals) != count:
        raise UsageError(f"{name}: expected {count} comma-separated numbers, got {text!r}")
    return vals


def float_list_type(count: Optional[int] = None) -> Callable[[str], List[float]]:
    """argparse ``type=`` for comma-separated numbers (errors become usage errors)."""

    def conv(text: str) -> List[float]:
        try:
            return parse_floats(text, count)
        except UsageError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    conv.__name__ = "comma-separated numbers"
    return conv


def int_pair_type(text: str) -> Tuple[int, int]:
    try:
        return parse_int_pair(text)
    except UsageError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


int_pair_type.__name__ = "WxH"


def progress(iterable, total: Optional[int] = None, desc: str = "", enable: bool = True):
    """tqdm progress bar on stderr (disabled when asked or when tqdm is missing)."""
    if not enable:
        return iterable
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover
        return iterable
    return tqdm(iterable, total=total, desc=desc, unit="frame", leave=False,
                file=sys.stderr, dynamic_ncols=True)


@contextlib.contextmanager
def quiet_cv() -> Iterator[None]:
    """Silence OpenCV's own stderr warnings (e.g. on an unreadable JPEG)."""
    import cv2
    try:
        old = cv2.getLogLevel()
        cv2.setLogLevel(0)
    except AttributeError:  # pragma: no cover
        old = None
    try:
        yield
    finally:
        if old is not None:
            cv2.setLogLevel(old)

