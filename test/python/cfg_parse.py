"""Shared by the cfg tests: the parameters declared in a dynamic_reconfigure .cfg."""
import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cfg_entries(name):
    """(parameter, description, default) of every `group.add(name, type, level, description, default, ...)`."""
    tree = ast.parse(open(os.path.join(ROOT, "cfg", name)).read())
    return [(n.args[0].value, n.args[3].value, ast.literal_eval(n.args[4])) for n in ast.walk(tree)
            if isinstance(n, ast.Call) and getattr(n.func, "attr", "") == "add" and len(n.args) >= 5]


def cfg_defaults(name):
    """{parameter: default}."""
    return {param: default for param, _, default in cfg_entries(name)}
