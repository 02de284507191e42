"""What the bench and a batch share: where independent solves run (execute.py), the tidy row of
one solve (row.py), and the files a solve leaves (outputs.py, figures.py). Below bench/ and
batch/, above solvers/."""
