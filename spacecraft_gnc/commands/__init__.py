"""Subcommands of ``gnc``. Each module defines ``register(subparsers)`` which adds its parser and sets
``func`` (a callable taking the parsed ``argparse.Namespace`` and returning an exit code).

Keep module import light (argparse only); import the cores inside ``func`` so ``gnc --help`` is fast.
"""
