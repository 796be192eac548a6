"""Python side of the project: a co-simulation master for the two FMUs and the main experiment.

`experiment.cosim` is the reusable master (also imported by the test suite); `experiment.run`
is the main job that reproduces the paper's Section IV sweep, figures and Table I.
"""
