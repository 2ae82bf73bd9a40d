"""Shared by the cfg-default tests: the defaults declared in a dynamic_reconfigure .cfg."""
import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cfg_defaults(name):
    """{parameter: default} of every `group.add(name, type, level, description, default, ...)`."""
    tree = ast.parse(open(os.path.join(ROOT, "cfg", name)).read())
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add" and len(node.args) >= 5:
            out[node.args[0].value] = ast.literal_eval(node.args[4])
    return out
