#!/usr/bin/env python3
"""Generate the expected Model Exchange results of five Modelica Reference FMUs
(BouncingBall, VanDerPol, Dahlquist, Stair, Feedthrough; FMI 2.0 and 3.0) with
FMPy's fixed-step forward Euler, and validate the FMUs with FMPy.

Usage (with the project's virtual environment, FMPy 0.3.32):

    .venv/bin/python examples/reference/generate.py FMUS_DIR [--out DIR]

FMUS_DIR holds the built Reference FMUs as FMUS_DIR/2.0/<Model>.fmu and
FMUS_DIR/3.0/<Model>.fmu (the layout of the Reference-FMUs release archives;
see README.md for how they were built).  The CSV files and summary.json are
written to --out (default: the directory of this script).

For every FMU:

* ``fmpy.validate_fmu`` is run and its problems are recorded;
* ``fmpy.simulate_fmu(fmu, fmi_type='ModelExchange', solver='Euler',
  step_size=h, output_interval=h, output=[...])`` is called, with
  h = DefaultExperiment/@stepSize, or, where the model has none, the value
  fmpy.simulate_fmu computes itself (10 ** (round(log10(stop - start)) - 3)),
  from the default start time to the default stop time;
* if that call fails, the error is recorded and two work-arounds that do not
  touch the FMU are tried:
    - ``solver='CVode'`` (argument-only; for FMUs without continuous states
      fmpy's CVode wrapper integrates a dummy state and never calls the FMU's
      continuous-state functions);
    - ``solver='Euler'`` with an ``fmu_instance`` whose continuous-state
      calls with zero states are answered by the importer instead of being
      passed to the FMU (fmi3Get/SetContinuousStates and
      fmi3GetContinuousStateDerivatives with nContinuousStates = 0).
  The CSV is written from the Euler work-around, and the script checks that
  it equals the CVode work-around's result value for value.

Recorded variables: all outputs and all continuous states, in FMPy's column
order, restricted to the types that FMPy's result array can hold
(FMI 2.0: Real, Integer, Enumeration, Boolean; FMI 3.0: Float32/64,
(U)Int8..64, Enumeration, Boolean -- not String, Binary or Clock).

CSV format: one header line of variable names (first column ``time``), then
one line per recorded sample.  Floating-point values are written with
``repr(float(v))`` (shortest decimal that round-trips to the same IEEE-754
double; Float32 values are converted to double exactly first), integers in
decimal, Booleans as 1/0.  FMPy records every solver step and, at every event,
an extra row with the same time: the first row of such a pair holds the values
before the event update, the second the values after it.
"""

import argparse
import hashlib
import json
import math
import os
import re
import sys
import traceback
import zipfile

import numpy as np

import fmpy
from fmpy import read_model_description, simulate_fmu
from fmpy.simulation import instantiate_fmu
from fmpy import extract
from fmpy.validation import validate_fmu

MODELS = ['BouncingBall', 'VanDerPol', 'Dahlquist', 'Stair', 'Feedthrough']
VERSIONS = [('2.0', 'fmi2'), ('3.0', 'fmi3')]

# variable types FMPy's Recorder can put into its result array
RECORDABLE = {
    '2.0': {'Real', 'Integer', 'Enumeration', 'Boolean'},
    '3.0': {'Float32', 'Float64', 'Int8', 'UInt8', 'Int16', 'UInt16', 'Int32', 'UInt32',
            'Int64', 'UInt64', 'Enumeration', 'Boolean'},
}

EXPECTED_FMPY_VERSION = '0.3.32'


def fmpy_default_step_size(start_time, stop_time):
    """The step size fmpy.simulate_fmu computes when step_size is None (FMPy 0.3.32)."""
    total_time = stop_time - start_time
    return float(10 ** (np.round(np.log10(total_time)) - 3))


def variables_to_record(md):
    """All outputs and all continuous states that FMPy can record (model variable order)."""
    states = {d.variable.derivative.name for d in (md.derivatives or [])}
    names, skipped = [], []
    for v in md.modelVariables:
        if v.name == 'time':
            continue
        if v.causality == 'output' or v.name in states:
            if v.type in RECORDABLE[md.fmiVersion]:
                names.append(v.name)
            else:
                skipped.append(f'{v.name} ({v.type})')
    return names, skipped


def fmt(value):
    """Format one value of a structured result row at full precision."""
    if isinstance(value, (bool, np.bool_)):
        return '1' if value else '0'
    if isinstance(value, (np.floating, float)):
        return repr(float(value))
    if isinstance(value, (np.integer, int)):
        return str(int(value))
    raise TypeError(f'unexpected value {value!r} of type {type(value)}')


def csv_name(name):
    if any(c in name for c in ',"\n'):
        return '"' + name.replace('"', '""') + '"'
    return name


def write_csv(path, result):
    with open(path, 'w', newline='\n') as f:
        f.write(','.join(csv_name(n) for n in result.dtype.names) + '\n')
        for row in result:
            f.write(','.join(fmt(row[n]) for n in result.dtype.names) + '\n')


def results_equal(a, b):
    if a.dtype.names != b.dtype.names or len(a) != len(b):
        return False
    return all(np.array_equal(a[n], b[n]) for n in a.dtype.names)


class CallLog:
    """Keeps the last FMI calls (fmpy's fmi_call_logger), with addresses masked."""

    def __init__(self, keep=3):
        self.keep = keep
        self.lines = []

    def __call__(self, message):
        self.lines.append(re.sub(r'0x[0-9a-fA-F]+', '0x…', message))
        del self.lines[:-self.keep]


def describe_exception(e):
    tb = traceback.extract_tb(e.__traceback__)
    where = [f'{os.path.basename(fr.filename)}:{fr.lineno} {fr.name}' for fr in tb[-4:]]
    return {'type': type(e).__module__ + '.' + type(e).__name__, 'message': str(e), 'traceback_tail': where}


def skip_zero_length_state_calls(fmu):
    """Work-around on the importer side: answer continuous-state calls with n = 0 without calling the FMU."""
    for name in ('getContinuousStates', 'setContinuousStates', 'getContinuousStateDerivatives', 'getDerivatives'):
        original = getattr(fmu, name, None)
        if original is None:
            continue

        def wrapper(values, n, _original=original):
            if n == 0:
                return None
            return _original(values, n)

        setattr(fmu, name, wrapper)


def simulate(path, md, kwargs, workaround=None, unzipdir=None):
    log = CallLog()
    try:
        if workaround == 'euler-skip-zero-state-calls':
            fmu = instantiate_fmu(unzipdir, md, 'ModelExchange', fmi_call_logger=log)
            skip_zero_length_state_calls(fmu)
            try:
                result = simulate_fmu(path, fmu_instance=fmu, model_description=md, **kwargs)
            finally:
                fmu.freeInstance()
        else:
            result = simulate_fmu(path, fmi_call_logger=log, **kwargs)
        return result, None
    except Exception as e:  # record exactly what happened
        info = describe_exception(e)
        info['last_fmi_calls'] = list(log.lines)
        return None, info


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('fmus_dir', help='directory with 2.0/<Model>.fmu and 3.0/<Model>.fmu')
    parser.add_argument('--out', default=os.path.dirname(os.path.abspath(__file__)),
                        help='output directory (default: the directory of this script)')
    args = parser.parse_args()

    if fmpy.__version__ != EXPECTED_FMPY_VERSION:
        print(f'warning: FMPy {fmpy.__version__} instead of {EXPECTED_FMPY_VERSION}', file=sys.stderr)

    os.makedirs(args.out, exist_ok=True)

    summary = {'fmpy_version': fmpy.__version__, 'numpy_version': np.__version__,
               'python_version': sys.version.split()[0], 'models': {}}

    for model in MODELS:
        for fmi_version, tag in VERSIONS:
            path = os.path.join(args.fmus_dir, fmi_version, model + '.fmu')
            key = f'{model}-{tag}'
            entry = summary['models'][key] = {'fmu': f'{fmi_version}/{model}.fmu'}

            with zipfile.ZipFile(path) as z:
                entry['modelDescription_sha256'] = hashlib.sha256(z.read('modelDescription.xml')).hexdigest()

            problems = validate_fmu(path)
            entry['validate'] = problems if problems else 'No problems found.'

            md = read_model_description(path, validate=False)
            de = md.defaultExperiment
            start = float(de.startTime) if de is not None and de.startTime is not None else 0.0
            stop = float(de.stopTime) if de is not None and de.stopTime is not None else start + 1.0
            if de is not None and de.stepSize is not None:
                h = float(de.stepSize)
                entry['step_size_source'] = 'DefaultExperiment/@stepSize'
            else:
                h = fmpy_default_step_size(start, stop)
                entry['step_size_source'] = ('no DefaultExperiment/@stepSize: fmpy.simulate_fmu default '
                                             '10**(round(log10(stop-start))-3)')
            entry['default_experiment'] = {
                'startTime': None if de is None else de.startTime,
                'stopTime': None if de is None else de.stopTime,
                'stepSize': None if de is None else de.stepSize,
            }
            entry.update(start_time=start, stop_time=stop, step_size=h, output_interval=h)

            names, skipped = variables_to_record(md)
            entry['recorded'] = names
            entry['not_recordable_by_fmpy'] = skipped

            kwargs = dict(fmi_type='ModelExchange', solver='Euler', step_size=h, output_interval=h,
                          start_time=start, stop_time=stop, output=names)
            entry['call'] = ('fmpy.simulate_fmu(fmu, ' + ', '.join(f'{k}={v!r}' for k, v in kwargs.items()) + ')')

            result, error = simulate(path, md, kwargs)
            entry['plain_call'] = 'ok' if error is None else error

            if error is not None:
                unzipdir = extract(path)
                try:
                    cv_kwargs = dict(kwargs, solver='CVode')
                    cv_result, cv_error = simulate(path, md, cv_kwargs)
                    entry['workaround_cvode'] = 'ok' if cv_error is None else cv_error
                    result, eu_error = simulate(path, md, kwargs, 'euler-skip-zero-state-calls', unzipdir)
                    entry['workaround_euler_skip_zero_state_calls'] = 'ok' if eu_error is None else eu_error
                finally:
                    import shutil
                    shutil.rmtree(unzipdir, ignore_errors=True)
                if result is not None and cv_result is not None:
                    entry['workarounds_identical'] = results_equal(result, cv_result)
                if result is not None:
                    entry['csv_from'] = 'workaround_euler_skip_zero_state_calls'
                elif cv_result is not None:
                    result = cv_result
                    entry['csv_from'] = 'workaround_cvode'

            if result is None:
                entry['csv'] = None
                print(f'{key}: FAILED', file=sys.stderr)
                continue

            csv_file = f'{model}-{tag}-me-euler.csv'
            write_csv(os.path.join(args.out, csv_file), result)
            times = result['time']
            entry['csv'] = csv_file
            entry['columns'] = list(result.dtype.names)
            entry['rows'] = int(len(result))
            entry['first_time'] = float(times[0])
            entry['last_time'] = float(times[-1])
            entry['event_rows'] = int(np.sum(times[1:] == times[:-1]))
            entry['final_row'] = {n: fmt(result[-1][n]) for n in result.dtype.names}
            print(f'{key}: {len(result)} rows -> {csv_file}'
                  + ('' if error is None else f' (plain call failed: {error["message"]})'))

    with open(os.path.join(args.out, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2, ensure_ascii=False)
        f.write('\n')


if __name__ == '__main__':
    main()
