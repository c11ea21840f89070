# __main__.py - `python -m ctl_lang` is the `ctl` command
from .cli import entry

entry()
