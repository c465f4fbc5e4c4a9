"""Drawing run files and setting them beside the paper: run directories read as plain data
(by ``difo_cli.runfiles.layout``), reference levels (``levels``), learning curves (``curves``), figures
(``plots``), the paper's own curves (``paper``, package data in ``paper/``) and the
reproduction report (``report``). Nothing here imports torch, SB3, the envs, the methods or
the validated recipe (``tests/test_layout.py``), so runs of any age read, plot and report,
quickly, on any machine. This file imports nothing, so importing one module stays light."""
