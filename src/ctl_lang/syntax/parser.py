# parser.py - program text -> syntax tree: grammar loading, the Transformer, syntax errors
"""Parse ctl_lang source into the frozen syntax tree of :mod:`ctl_lang.syntax.ast`.

The grammar is ``grammar/ctl.lark``, shipped inside the package; it is loaded once per process
(and Lark caches the built LALR tables on disk). Syntax errors become :class:`CtlSyntaxError`
with the place, what was found, what was expected, and a hint for the common mistakes.
"""

from __future__ import annotations

import contextvars
import functools
import re
from importlib import resources
from pathlib import Path
from typing import Optional

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedInput

from ..errors import CtlSyntaxError
from . import ast

__all__ = ["parse", "parse_fast", "load_grammar", "grammar_text", "is_complete"]

_SOURCE_GRAMMAR = Path(__file__).resolve().parents[3] / "grammar" / "ctl.lark"


def grammar_text() -> str:
    """The grammar, from the installed package if it is there, else from the source tree."""
    packaged = resources.files("ctl_lang").joinpath("grammar/ctl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    return _SOURCE_GRAMMAR.read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def load_grammar() -> Lark:
    """The LALR parser, built once per process (its tables are cached on disk by Lark)."""
    # The AST is built while parsing (Lark's inline transformer): no parse tree is made and no
    # second pass runs, which roughly halves the time per line. Keywords are kept so that each
    # node's span starts at its keyword; `_Inline` drops them before building the node.
    return Lark(
        grammar_text(),
        parser="lalr",
        strict=True,
        keep_all_tokens=True,
        maybe_placeholders=True,
        cache=_cache_path(),
        transformer=_Inline(_ToAst()),
        postlex=_WholeWords(grammar_text()),
    )


# ---- keywords are whole words ------------------------------------------------------------------
# Lark's contextual lexer tries only the terminals the parser can take next. Where a keyword can
# come but a name cannot (the start of a statement), `taskgo {}` lexed as `task` `go`, and
# `rungo` ran task `go`; where a name can come too, a word run into the number before it
# (`zeta = 0.75compliance`) lexed as `0.75` `compliance`. Every word the parser gets — a keyword
# or a name — is therefore checked against the text around it: a letter, digit or `_` right
# before or after it is an error. The check is a post-lexer, so it sees each token after Lark
# has decided its type (a name that is a keyword is retyped after Lark's own callbacks run).

_SOURCE: contextvars.ContextVar[Optional[str]] = contextvars.ContextVar("ctl_source", default=None)
_WORD_CHAR = re.compile(r"[A-Za-z0-9_]")


class _GluedKeyword(Exception):
    """A word (keyword or name) run together with the word or number before or after it."""

    def __init__(self, token: Token, word: str, start: int):
        super().__init__(word)
        self.token, self.word, self.start = token, word, start


class _WholeWords:
    """Lark post-lexer: passes the tokens on, refusing a word glued to its neighbours."""

    always_accept = ()

    def __init__(self, grammar: str):
        words = set(re.findall(r'"([A-Za-z_][A-Za-z0-9_]*)"', grammar))
        self.types = frozenset({word.upper() for word in words} | {"NAME"})  # Lark names keywords so

    def process(self, stream):
        types = self.types
        for token in stream:
            if token.type in types:
                _whole_word(token)
            yield token


def _whole_word(token: Token) -> None:
    text = _SOURCE.get()
    start, end = token.start_pos, token.end_pos
    if text is None or text[start:end] != token:  # not lexing the program being parsed
        return
    before = start > 0 and _WORD_CHAR.match(text, start - 1)
    after = end < len(text) and _WORD_CHAR.match(text, end)
    if before or after:
        lo, hi = start, end
        while lo > 0 and (_WORD_CHAR.match(text, lo - 1) or text[lo - 1] == "." and lo < start):
            lo -= 1
        while hi < len(text) and _WORD_CHAR.match(text, hi):
            hi += 1
        raise _GluedKeyword(token, text[lo:hi], lo)


def _glued_diagnostic(exc: _GluedKeyword, text: str, path: str):
    from ..errors import Diagnostic
    line = text.count("\n", 0, exc.start) + 1
    col = exc.start - (text.rfind("\n", 0, exc.start) + 1) + 1
    word, token = exc.word, exc.token
    keyword = str(token)
    rest = word[len(keyword):] if word.startswith(keyword) else None
    lead = word[:len(word) - len(keyword)] if word.endswith(keyword) else None
    if rest and len(word) <= 40 and token.type != "NAME":
        hint = (f"did you mean `{keyword}`? A keyword is a whole word: write `{keyword} {rest}` "
                f"if `{rest}` is a name")
    elif lead and lead[0] in "0123456789." and len(word) <= 40:
        hint = (f"a number and a word run together: write `{lead} {keyword}`; only a unit may "
                "touch its number (`10mm`)")
    elif token.type == "NAME":
        hint = "names and keywords are whole words, separated by spaces or punctuation"
    else:
        hint = f"`{keyword}` is a keyword; keywords are whole words, separated by spaces"
    shown = word if len(word) <= 40 else word[:39] + "…"
    return Diagnostic(f"unknown word `{shown}`", line, col, path, hint=hint,
                      end_col=col + min(len(word), 40), code="syntax")


def _cache_path():
    """Where Lark keeps the built tables, or False for no cache.

    The cache is a pickle, and loading a pickle runs code: so it lives only in the user's private
    cache folder (:func:`ctl_lang.units.private_cache_dir`), as a file only they can write. Never
    Lark's own fallback, a predictable name in the shared temporary folder where anyone could
    plant one. Lark checks the file's first line, a hash of the grammar and options, before it
    loads it, and rebuilds on a mismatch or a broken file; the name carries Lark's and Python's
    versions.
    """
    import sys

    import lark

    from ..units import private_cache_dir, private_file

    folder = private_cache_dir()
    if folder is None:
        return False
    path = folder / f"grammar-lark{lark.__version__}-py{sys.version_info[0]}{sys.version_info[1]}.cache"
    return str(path) if private_file(path) else False


# ---- parse tree -> AST -----------------------------------------------------------------------

class _ToAst:
    """Builds AST nodes bottom-up; one method per grammar rule or alias.

    Each method gets the node's span and its children without keyword and punctuation tokens.
    """

    # statements
    def start(self, span, items):
        return ast.Program(tuple(items), span)

    def world_stmt(self, span, items):
        target, *rest = items
        params = tuple(rest[0]) if rest and rest[0] is not None else ()
        if target.type == "STRING":
            return ast.WorldStmt(None, target[1:-1], params, span)
        return ast.WorldStmt(str(target), None, params, span)

    def world_params(self, span, items):
        return _Seq(items, span)

    def kwarg(self, span, items):
        return ast.Kwarg(str(items[0]), items[1], span)

    def robot_stmt(self, span, items):
        return ast.RobotStmt(tuple(items), span)

    def position_loop(self, span, items):
        return ast.PositionLoop(tuple(items), span)

    def compliance(self, span, items):
        if len(items) == 1 and not isinstance(items[0], (ast.DirValue, _Centre)):
            return ast.Compliance(items[0], (), None, span)
        centres = [i.point for i in items if isinstance(i, _Centre)]
        return ast.Compliance(None, tuple(i for i in items if isinstance(i, ast.DirValue)),
                              centres[0] if centres else None, span)

    def centre(self, span, items):
        return _Centre(items[0])

    def tuple(self, span, items):
        return ast.Tuple(tuple(items), span)

    def robot_choice(self, span, items):
        return ast.RobotChoice(str(items[0]), str(items[1]), span)

    def dir_value(self, span, items):
        return ast.DirValue(str(items[0]), items[1], span)

    def setting(self, span, items):
        return ast.Setting(str(items[0]), items[1], span)

    def limit(self, span, items):
        return ast.Limit(str(items[0]), items[1], span)

    def _keyword(self, span, items):
        return _Word(items[0], span)

    setting_key = robot_choice_key = limit_kind = subject = track_source = compare_op = measure_kind = _keyword
    move_to_frame = _keyword

    def param_stmt(self, span, items):
        return ast.ParamStmt(str(items[0]), items[1], span)

    def frame_stmt(self, span, items):
        return ast.FrameStmt(str(items[0]), tuple(items[1:]), span)

    def origin_tool(self, span, items):
        return ast.OriginTool(span)

    def origin_world(self, span, items):
        return ast.OriginWorld(items[0], items[1], items[2] if len(items) > 2 else None, span)

    def orientation_tracked(self, span, items):
        return ast.Orientation("tracked", None, span)

    def orientation_tool(self, span, items):
        return ast.Orientation("tool", None, span)

    def orientation_world(self, span, items):
        return ast.Orientation("world", items[0] if items else None, span)

    def constraint(self, span, items):
        return ast.Constraint(str(items[0]), span)

    def feedforward(self, span, items):
        return ast.Feedforward(str(items[0]), items[1], len(items) > 2, span)

    def in_world(self, span, items):
        return True

    def task_stmt(self, span, items):
        name = str(items[0])
        params = ()
        body = items[1:]
        if body and isinstance(body[0], tuple):
            params, body = tuple(body[0]), body[1:]
        elif body and body[0] is None:
            body = body[1:]
        return ast.TaskStmt(name, params, tuple(body), span)

    def task_params(self, span, items):
        return _Seq((i for i in items if i is not None), span)

    def task_param(self, span, items):
        return ast.TaskParam(str(items[0]), items[1] if len(items) > 1 else None, span)

    def run_stmt(self, span, items):
        args = tuple(items[1]) if len(items) > 1 and items[1] is not None else ()
        return ast.RunStmt(str(items[0]), args, span)

    def call_args(self, span, items):
        return _Seq((i for i in items if i is not None), span)

    def call_arg(self, span, items):
        if len(items) == 2:
            return ast.CallArg(str(items[0]), items[1], span)
        return ast.CallArg(None, items[0], span)

    # control flow
    def retry_stmt(self, span, items):
        on_fail = items[2] if len(items) > 2 and items[2] is not None else None
        return ast.RetryStmt(items[0], tuple(items[1]), tuple(on_fail) if on_fail is not None else None, span)

    def on_fail(self, span, items):
        return items[0]

    def if_stmt(self, span, items):
        orelse = items[2] if len(items) > 2 and items[2] is not None else None
        return ast.IfStmt(items[0], tuple(items[1]), tuple(orelse) if orelse is not None else None, span)

    def else_branch(self, span, items):
        branch = items[0]
        return (branch,) if isinstance(branch, ast.IfStmt) else branch

    def block(self, span, items):
        return _Seq(items, span)

    def let_stmt(self, span, items):
        return ast.LetStmt(str(items[0]), items[1], span)

    # moves
    def move_stmt(self, span, items):
        frame = str(items[0])
        until = items[-1] if items[1:] and isinstance(items[-1], ast.Until) else None
        body = tuple(i for i in items[1:] if not isinstance(i, ast.Until))
        return ast.MoveStmt(frame, body, until, span)

    def move_to_stmt(self, span, items):
        until = items[-1] if isinstance(items[-1], ast.Until) else None
        values = [i for i in items[1:] if i is not None and not isinstance(i, ast.Until)]
        return ast.MoveToStmt(str(items[0]), tuple(values[:-1]), values[-1], until, span)

    def velocity_dir(self, span, items):
        return ast.VelocityDir(str(items[0]), items[1], span)

    def force_dir(self, span, items):
        law = next((i for i in items[2:] if isinstance(i, ast.Law)), None)
        cap = next((i.value for i in items[2:] if isinstance(i, _Cap)), None)
        return ast.ForceDir(str(items[0]), items[1], law, cap, span=span)

    def speed_cap(self, span, items):
        return _Cap(items[0])

    def track_dir(self, span, items):
        law = items[2] if len(items) > 2 else None
        return ast.TrackDir(str(items[0]), str(items[1]), law, span)

    def law(self, span, items):
        args = tuple(items[1]) if len(items) > 1 and items[1] is not None else ()
        return ast.Law(str(items[0]), args, span)

    def law_args(self, span, items):
        return _Seq((i for i in items if i is not None), span)

    def until_single(self, span, items):
        cond, duration = self._line_duration(items[0])
        outcome = items[1] if len(items) > 1 and items[1] is not None else None
        line = ast.UntilLine(cond, duration, outcome or ast.Outcome("next", None, items[0].span), span)
        return ast.Until((line,), False, span)

    def until_block(self, span, items):
        return ast.Until(tuple(items), True, span)

    def until_line(self, span, items):
        cond, duration = self._line_duration(items[0])
        return ast.UntilLine(cond, duration, items[-1], span)

    def _line_duration(self, cond):
        """(condition, duration of the line): a ``for`` that ends the line, outside parentheses,
        holds the whole line (``a or b for 0.2 s`` holds ``a or b``), as before ``for`` could
        follow each comparison; so existing programs keep their syntax tree and meaning."""
        held = _trailing_held(cond, self.grouped)
        if held is None:
            return cond, None
        return _without(cond, held), held.duration

    def held(self, span, items):
        return ast.Held(items[0], items[1], span)

    def held_group(self, span, items):
        return ast.Held(items[0], items[1], span)

    def group(self, span, items):
        self.grouped.add(id(items[0]))  # a parenthesised condition: a `for` in it stays there
        return items[0]

    def outcome_next(self, span, items):
        return ast.Outcome("next", None, span)

    def outcome_done(self, span, items):
        return ast.Outcome("done", None, span)

    def outcome_fail(self, span, items):
        message = items[0][1:-1] if items and items[0] is not None else None
        return ast.Outcome("fail", message, span)

    # conditions
    def or_(self, span, items):
        return ast.BoolOp("or", items[0], items[1], span)

    def and_(self, span, items):
        return ast.BoolOp("and", items[0], items[1], span)

    def not_(self, span, items):
        return ast.Not(items[0], span)

    def comparison(self, span, items):
        return ast.Compare(str(items[1]), items[0], items[2], span)

    # expressions
    def _binop(op):
        def method(self, span, items):
            return ast.BinOp(op, items[0], items[1], span)
        return method

    add, sub, mul, div = _binop("+"), _binop("-"), _binop("*"), _binop("/")
    del _binop

    def neg(self, span, items):
        return ast.Neg(items[0], span)

    def quantity(self, span, items):
        number, unit = items[0], items[1] if len(items) > 1 else None
        return ast.Quantity(float(number), str(unit) if unit is not None else None,
                            str(number), span)

    def name(self, span, items):
        return ast.Name(str(items[0]), span)

    def call(self, span, items):
        return ast.Call(str(items[0]), tuple(i for i in items[1:] if i is not None), span)

    def measure(self, span, items):
        return ast.Measure(str(items[0]), str(items[1]), span)

    def global_measure(self, span, items):
        return ast.Measure(None, str(items[0]), span)


def _trailing_held(cond, grouped: set):
    """The ``Held`` that ends ``cond`` as written (down the right of ``and``/``or`` and into
    ``not``, never into parentheses), or None."""
    node = cond
    while id(node) not in grouped:
        if isinstance(node, ast.Held):
            return node
        if isinstance(node, ast.BoolOp):
            node = node.right
        elif isinstance(node, ast.Not):
            node = node.operand
        else:
            return None
    return None


def _join(first: ast.Span, last: ast.Span) -> ast.Span:
    return ast.Span(first.line, first.col, last.end_line, last.end_col, first.start_pos, last.end_pos)


def _without(node, held: ast.Held):
    """``node`` with ``held`` replaced by the condition it holds (spans end where that ends)."""
    if node is held:
        return held.cond
    if isinstance(node, ast.BoolOp):
        right = _without(node.right, held)
        return ast.BoolOp(node.op, node.left, right, _join(node.span, right.span))
    operand = _without(node.operand, held)
    return ast.Not(operand, _join(node.span, operand.span))


class _Word(str):
    """A keyword that is a value (`force`, `<=`, ...), with its span for the parent node."""

    def __new__(cls, text, span):
        self = super().__new__(cls, text)
        self.span = span
        return self


class _Cap:
    """``limit SPEED`` of a force direction, until the direction takes it."""

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value


class _Centre:
    """``centre at (x, y, z)`` inside a compliance block, until the block takes it."""

    __slots__ = ("point",)

    def __init__(self, point):
        self.point = point


class _Seq(tuple):
    """A bracketed list of children (arguments, params) that remembers its span."""

    def __new__(cls, items, span):
        self = super().__new__(cls, items)
        self.span = span
        return self


_NAMED = frozenset({"NAME", "NUMBER", "UNIT", "STRING"})
_NESTING_RULES = frozenset({"neg", "add", "sub", "mul", "div", "call", "not_", "and_", "or_", "held",
                            "held_group"})
MAX_NESTING = 200


class _TooDeep(Exception):
    def __init__(self, span):
        self.span = span
# Rules whose value is the keyword itself (`!rule` in the grammar): they get their tokens.
_KEYWORD_RULES = frozenset({"setting_key", "robot_choice_key", "limit_kind", "subject", "track_source", "compare_op",
                            "measure_kind", "global_measure", "move_to_frame"})


def _bounds(children) -> ast.Span:
    """The span from the first to the last positioned child (tokens and nodes)."""
    for c in children:
        if type(c) is Token:
            line, col, start = c.line, c.column, c.start_pos
            break
        span = getattr(c, "span", None)
        if span is not None:
            line, col, start = span.line, span.col, span.start_pos
            break
    else:
        return ast.NOWHERE
    for c in reversed(children):
        if type(c) is Token:
            return ast.Span(line, col, c.end_line, c.end_column, start, c.end_pos)
        span = getattr(c, "span", None)
        if span is not None:
            return ast.Span(line, col, span.end_line, span.end_col, start, span.end_pos)


class _Inline:
    """Lark callbacks (called as each rule is reduced) that feed :class:`_ToAst`.

    The grammar keeps every token (``keep_all_tokens``) so spans start at the keyword; here the
    span is taken from all children and the anonymous tokens (keywords, punctuation) are dropped.
    """

    def __init__(self, builder: _ToAst):
        self.depth: dict[int, int] = {}  # nesting depth of expression nodes, by id, per parse
        self.builder = builder
        for name in dir(builder):
            if not name.startswith("_"):
                wrapped = self._wrap(getattr(builder, name), name in _KEYWORD_RULES)
                if name in _NESTING_RULES:
                    wrapped = self._limit_depth(wrapped)
                setattr(self, name, wrapped)
        builder.grouped = set()  # ids of parenthesised conditions, per parse

    def _limit_depth(self, callback):
        # LALR parsing is iterative, but later passes walk the tree recursively: refuse
        # nesting deep enough to exhaust Python's stack (no real program comes near it).
        depth = self.depth

        def limited(children):
            node = callback(children)
            d = 1
            for c in children:
                if type(c) is not Token and isinstance(c, ast.Node):
                    below = depth.get(id(c), 0)
                    if below >= d:
                        d = below + 1
            if d > MAX_NESTING:
                raise _TooDeep(node.span)
            depth[id(node)] = d
            return node
        return limited

    @staticmethod
    def _wrap(method, keep_tokens: bool):
        if keep_tokens:
            return lambda children: method(_bounds(children), children)

        def callback(children):
            return method(_bounds(children), [c for c in children
                                              if type(c) is not Token or c.type in _NAMED])
        return callback

    def __default__(self, data, children, span):
        if data.startswith("_"):  # Lark's own helper rules (repetitions) are spliced by Lark
            return Tree(data, children)
        # an inlined rule (`?factor`, `?cond_atom`) written with brackets or a sign:
        # its one real child is the value
        real = [c for c in children if type(c) is not Token or c.type in _NAMED]
        return real[0] if len(real) == 1 else real


# ---- parsing and syntax errors ---------------------------------------------------------------

def parse(text: str, path: str = "<input>") -> ast.Program:
    """Parse a whole program; raise :class:`CtlSyntaxError` on the first syntax error."""
    program = parse_fast(text)
    if program is not None:
        return program
    parser = load_grammar()
    parser.options.transformer.depth.clear()
    parser.options.transformer.builder.grouped.clear()
    reset = _SOURCE.set(text)
    try:
        return parser.parse(text)
    except _GluedKeyword as exc:
        raise CtlSyntaxError(_glued_diagnostic(exc, text, path), text) from None
    except UnexpectedInput as exc:
        _SOURCE.set(None)  # the diagnosis parses example texts of its own
        raise CtlSyntaxError(_diagnose(exc, text, path), text) from None
    except (_TooDeep, RecursionError) as exc:
        span = getattr(exc, "span", None)
        raise CtlSyntaxError(too_deep(path, span), text) from None
    finally:
        _SOURCE.reset(reset)
        parser.options.transformer.depth.clear()
        parser.options.transformer.builder.grouped.clear()


@functools.lru_cache(maxsize=None)
def _fast_parser():
    from .scan import FastParser
    parser = load_grammar()
    lalr = _lalr(parser)
    return FastParser(parser.lexer_conf.terminals, parser.lexer_conf.ignore, lalr.parse_table, lalr.callbacks)


def _lalr(parser: Lark):
    return parser.parser.parser.parser  # Lark's LALR loop, with the transformer's callbacks


def parse_fast(text: str, tokens: Optional[list] = None) -> Optional[ast.Program]:
    """The program parsed on the fast path (:mod:`.scan`), or None where only Lark's lexer
    and loop can say what the text is: a syntax error, or a token the fast path leaves to them.

    Same parse table, same callbacks, same tokens: a result here is the result of the full path.
    """
    from .scan import Fallback
    inline = load_grammar().options.transformer
    inline.depth.clear()
    inline.builder.grouped.clear()
    try:
        return _fast_parser().parse(text, tokens)
    except (Fallback, _TooDeep, RecursionError):  # the full path reports them in its words
        return None
    finally:
        inline.depth.clear()
        inline.builder.grouped.clear()


def too_deep(path: str, span: ast.Span | None = None):
    """The diagnostic for a program nested beyond what ctl_lang reads."""
    from ..errors import Diagnostic
    line, col = (span.line, span.col) if span else (1, 1)
    return Diagnostic(f"the program is nested too deeply to be read (more than {MAX_NESTING} levels)", line, col, path,
                      hint="split long expressions and deep parentheses with params")


def is_complete(text: str) -> bool:
    """True when ``text`` is a sequence of whole statements (used by the REPL for continuation).

    Incomplete means the parser could still accept more input at the end (an open ``{`` or a
    move without its block); a real syntax error counts as complete, so it gets reported.
    """
    parser = load_grammar()
    try:
        interactive = parser.parse_interactive(text)
        interactive.exhaust_lexer()
    except UnexpectedInput:
        # a bad character is an error to report now; so is an unterminated string, which cannot
        # be continued (a string ends on its line): waiting for more made the REPL swallow the
        # rest of the session into it
        return True
    accepts = interactive.accepts()
    return "$END" in accepts or not accepts


from .labels import diagnose as _diagnose  # noqa: E402  (labels needs the parser above)
