# experiments - the ctl_lang programs `ctl reproduce` runs (package data; see ../claims.py)
