"""Python side of the project: masters for the helicopter FMUs, the main experiment and studies.

The masters run the paper's closed loop of the plant `Helicopter2DOF` and the controller
`QuantizedAdaptiveController` through fmpy, in FMI 2.0 or 3.0:

  coupling        the FMU wrapper and the plant-controller exchange every master is built on
  cosim           the fixed-step Co-Simulation master: run_closed_loop, the sweep over l,
                  run_open_loop (the test suite's entry point too)
  me_master       the loop as one ODE through the FMUs' Model Exchange interface
  libcosim_order  the loop in the order libcosim's fixed-step algorithm calls the FMUs
  run             the main job (build/experiment.sh): the paper's Section IV sweep, its
                  figures and Table I

and, through the native runner (aero-fmu-run, with AeroDAQ between plant and controller when
asked), `study` (parameter studies on Dask, with study_task, study_report and study_rerun) and
`calibrate` (hardware-like effects fitted to the l = 0 hardware row of Table I,
build/calibrate.sh).
"""
