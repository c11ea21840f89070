# syntax - the front of the pipeline: grammar loading and parse tree -> AST
from .parser import is_complete, load_grammar, parse

__all__ = ["parse", "load_grammar", "is_complete"]
