"""Reproduction of the report: its open-loop simulations (§3) and closed loops (§4), as PNG figures.

Run it with ``python -m baselines.report --out results/report`` (the command line is
:mod:`baselines.report.__main__`). One module per vehicle, each with ``open_loop(out_dir)`` and
``reproduce_report(out_dir)`` and the runners and report initial conditions behind them:

==========================================  ====================================================================
Module                                      Runs (report section)
==========================================  ====================================================================
:mod:`baselines.report.helicopter`          linear closed loop of the near-hover model, nonlinear X-Cell 60
                                            counterpart (§4.2); hover-trim flapping pulse (§3.2.1)
:mod:`baselines.report.hexacopter`          z = cos t with attitude regulation (§4.1), Firefly variants, hover
                                            from an offset; roll-differential open loop (§3.3.2)
:mod:`baselines.report.tiltquad`            DFL tracking, continuous and zero-order hold (§4.3); tilt-rate
                                            pulse open loop (§3.4.3)
==========================================  ====================================================================

The controllers themselves live in :mod:`baselines.helicopter`, :mod:`baselines.hexacopter` and
:mod:`baselines.tiltquad`; this package imports them, never the reverse.
"""
