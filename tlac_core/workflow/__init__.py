"""Store-backed workflows shared by the ``tlac`` command and the dashboard's services:
run or load case sets, prepare TLAC setups from baseline runs, and build the reports."""
