"""Executes a notebook in place of a reader (nbclient, the kernel of this Python) and fails on
the first error; the notebook file itself is not changed (its outputs stay stripped)."""
import sys

import nbclient
import nbformat

path = sys.argv[1]
nb = nbformat.read(path, as_version=4)
if any(c.get("outputs") for c in nb.cells if c.cell_type == "code"):
    sys.exit(f"{path}: has outputs; commit it stripped")
nbclient.NotebookClient(nb, timeout=300, kernel_name="python3").execute()
print(f"{path}: {sum(c.cell_type == 'code' for c in nb.cells)} code cells ran")
