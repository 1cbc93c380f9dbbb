"""convoy report: the paper's figures (Ramirez-Neria et al. 2023) and a Markdown report from
convoy run records (DIR/run.record, DIR/summary.json). Run it as report/run_report.py (what
`convoy report` does); the modules:

  records        reads a run directory into a Run (header, events, footer, per-robot series)
  scenario_text  the robots' torque limits, from the scenario text in the record's header
  indices        the indices J over time and summary.json's per-robot figures (numpy only)
  geometry       the ground surface of inclined platforms, the 3D figure's z scale and view
  plot_style     what the figures share: colours, line styles, legends (matplotlib)
  figures        the 2D figures, and write_figures() for all of them (matplotlib)
  figures_3d     trajectories_3d.png (matplotlib)
  markdown       report.md
  csv_export     <run>_ticks.csv (--csv)
  cli            the command line: arguments, order of work, exit status

Only plot_style, figures and figures_3d import matplotlib (cli imports them after checking that
it is there); everything else needs numpy and protobuf only.
"""
