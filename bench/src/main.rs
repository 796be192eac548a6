//! The per-step cost of both FMUs, in one run pinned to one core: the plain C baselines, the
//! real shared library through dlopen, and the Rust instance called directly. Run it through
//! `build/bench.sh`, which builds the release library first; `--help` lists the options.
//!
//! Per run each implementation gets a fresh instance and is timed as the reference harness
//! (shared/bench/fmi2-harness.c) times an FMU: N loops {fmi2SetReal(inputs); fmi2DoStep(t, h);
//! fmi2GetReal(outputs)}, then M fmi2GetReal alone, M fmi2SetReal alone and N fmi2DoStep
//! alone. The implementations take turns run by run (C, .so, Rust, C, .so, Rust, ...), so a
//! change of machine speed shows in all three.

use aero_fmu_bench::abi::Api;
use aero_fmu_bench::agreement::{self, Agreement, H};
use aero_fmu_bench::fmu::{CFmu, CONTROLLER, DirectFmu, Fmu, Model, PLANT, check, library_guid};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const USAGE: &str = "usage: aero-fmu-bench [options]
  --cpu N         pin the process to core N (default 1)
  --quick         a short smoke run (N = 20000, M = 200000, 3 runs, 2 rounds)
  --n N           loop iterations and fmi2DoStep-alone calls per run (default 1000000)
  --m M           fmi2GetReal-alone and fmi2SetReal-alone calls per run (default 10000000)
  --runs R        runs per round, each implementation a fresh instance each run (default 5)
  --rounds K      rounds (default 2); statistics are over all R x K runs
  --lib PATH      the shared library (default <target>/release/libaero_fmu.so)
  --fixed-inputs  feed the controller fixed measurements 0, 0, 0, 0 (the reference harness's
                  default for four inputs) instead of its closed loop's plant outputs
The plant's inputs are u1 = 8, u2 = 6 V, as the reference harness sets them.";

/// Steps of the opening comparison of the implementations.
const AGREEMENT_STEPS: usize = 1000;

struct Options {
    cpu: usize,
    n: usize,
    m: usize,
    runs: usize,
    rounds: usize,
    library: PathBuf,
    fixed_inputs: bool,
}

fn default_library() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("release/libaero_fmu.so")
}

fn parse(mut args: impl Iterator<Item = String>) -> Result<Options, String> {
    let (mut cpu, mut n, mut m, mut runs, mut rounds, mut library) = (1, None, None, None, None, None);
    let (mut quick, mut fixed_inputs) = (false, false);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        let number = |name: &str, v: String| v.parse::<usize>().map_err(|e| format!("{name} {v}: {e}"));
        match arg.as_str() {
            "--help" | "-h" => return Err(String::new()),
            "--quick" => quick = true,
            "--fixed-inputs" => fixed_inputs = true,
            "--cpu" => cpu = number("--cpu", value("--cpu")?)?,
            "--n" => n = Some(number("--n", value("--n")?)?),
            "--m" => m = Some(number("--m", value("--m")?)?),
            "--runs" => runs = Some(number("--runs", value("--runs")?)?),
            "--rounds" => rounds = Some(number("--rounds", value("--rounds")?)?),
            "--lib" => library = Some(PathBuf::from(value("--lib")?)),
            other => return Err(format!("unknown option {other}")),
        }
    }
    let (dn, dm, druns) = if quick { (20_000, 200_000, 3) } else { (1_000_000, 10_000_000, 5) };
    let o = Options {
        cpu,
        n: n.unwrap_or(dn),
        m: m.unwrap_or(dm),
        runs: runs.unwrap_or(druns),
        rounds: rounds.unwrap_or(2),
        library: library.unwrap_or_else(default_library),
        fixed_inputs,
    };
    if o.n == 0 || o.m == 0 || o.runs == 0 || o.rounds == 0 {
        return Err("--n, --m, --runs and --rounds must be positive".into());
    }
    Ok(o)
}

/// Pin this process (its only thread) to `cpu`, and check that it runs there.
fn pin(cpu: usize) -> Result<(), String> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(format!("--cpu {cpu}: beyond CPU_SETSIZE"));
    }
    // SAFETY: a zeroed cpu_set_t is the empty set; the call reads size_of::<cpu_set_t>() bytes.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(format!("sched_setaffinity to core {cpu}: {}", std::io::Error::last_os_error()));
        }
        let now = libc::sched_getcpu();
        if now != cpu as i32 {
            return Err(format!("pinned to core {cpu} but running on {now}"));
        }
    }
    Ok(())
}

/// CPU model and number of logical CPUs, from /proc/cpuinfo.
fn machine() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = info
        .lines()
        .find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| "unknown CPU".into());
    let cpus = info.lines().filter(|l| l.starts_with("processor")).count();
    format!("{model}, {cpus} logical CPUs")
}

/// The values set at every step: one row, or one row per step.
struct Inputs {
    values: Vec<f64>,
    width: usize,
    stride: usize,
}

impl Inputs {
    fn fixed(values: &[f64]) -> Inputs {
        Inputs { values: values.to_vec(), width: values.len(), stride: 0 }
    }
    fn per_step(values: Vec<f64>, width: usize) -> Inputs {
        Inputs { values, width, stride: width }
    }
    #[inline]
    fn row(&self, i: usize) -> &[f64] {
        let start = i * self.stride;
        &self.values[start..start + self.width]
    }
}

#[derive(Clone, Copy)]
enum Way {
    C,
    Library,
    Rust,
}

const WAYS: [Way; 3] = [Way::C, Way::Library, Way::Rust];

impl Way {
    fn label(self) -> &'static str {
        match self {
            Way::C => "C baseline (-O2)",
            Way::Library => "libaero_fmu.so",
            Way::Rust => "direct Rust",
        }
    }
    fn key(self) -> &'static str {
        match self {
            Way::C => "c",
            Way::Library => "so",
            Way::Rust => "rust",
        }
    }
}

/// Nanoseconds per loop, fmi2DoStep, fmi2GetReal and fmi2SetReal, in that order.
type Times = [f64; 4];
const COLUMNS: usize = 4;

fn per(start: Instant, count: usize) -> f64 {
    start.elapsed().as_nanos() as f64 / count as f64
}

/// One run on a fresh instance, as the reference harness times it.
fn run(fmu: &mut impl Fmu, model: &Model, inputs: &Inputs, n: usize, m: usize) -> Result<Times, String> {
    let (ins, outs) = (model.inputs, model.outputs);
    let mut y = [0.0; 8];
    let y = &mut y[..outs.len()];
    let mut acc = 0.0;

    let start = Instant::now();
    for i in 0..n {
        check(fmu.set_real(ins, inputs.row(i)), "fmi2SetReal")?;
        check(fmu.do_step(i as f64 * H, H), "fmi2DoStep")?;
        check(fmu.get_real(outs, y), "fmi2GetReal")?;
        acc += y[0];
    }
    let loop_ns = per(start, n);

    let start = Instant::now();
    for _ in 0..m {
        check(fmu.get_real(outs, y), "fmi2GetReal")?;
        acc += y[0];
    }
    let get_ns = per(start, m);

    let last = inputs.row(n - 1);
    let start = Instant::now();
    for _ in 0..m {
        check(fmu.set_real(ins, last), "fmi2SetReal")?;
    }
    let set_ns = per(start, m);

    // Continues from t = N h with the inputs held, as the harness does.
    let start = Instant::now();
    for i in n..2 * n {
        check(fmu.do_step(i as f64 * H, H), "fmi2DoStep")?;
    }
    let step_ns = per(start, n);

    black_box(acc);
    Ok([loop_ns, step_ns, get_ns, set_ns])
}

fn measure(model: &Model, way: Way, library: Api, inputs: &Inputs, o: &Options) -> Result<Times, String> {
    let init: Vec<_> = model.inputs.iter().copied().zip(inputs.row(0).iter().copied()).collect();
    let result = match way {
        Way::C => run(&mut CFmu::start((model.baseline)(), model.baseline_guid, &init)?, model, inputs, o.n, o.m),
        Way::Library => run(&mut CFmu::start(library, &library_guid(model), &init)?, model, inputs, o.n, o.m),
        Way::Rust if core::ptr::eq(model.info, PLANT.info) => run(&mut DirectFmu::<aero_models::Helicopter>::start(&init)?, model, inputs, o.n, o.m),
        Way::Rust => run(&mut DirectFmu::<aero_models::Controller>::start(&init)?, model, inputs, o.n, o.m),
    };
    result.map_err(|e| format!("{} {}: {e}", model.name, way.label()))
}

/// Median, minimum, maximum.
fn stats(values: &[f64]) -> (f64, f64, f64) {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let k = v.len();
    let median = if k % 2 == 1 { v[k / 2] } else { 0.5 * (v[k / 2 - 1] + v[k / 2]) };
    (median, v[0], v[k - 1])
}

/// samples[way][round] holds that round's runs.
struct Samples(Vec<Vec<Vec<Times>>>);

impl Samples {
    fn column(&self, way: usize, col: usize) -> Vec<f64> {
        self.0[way].iter().flatten().map(|t| t[col]).collect()
    }
    fn median(&self, way: usize, col: usize) -> f64 {
        stats(&self.column(way, col)).0
    }
}

fn report(model: &Model, samples: &Samples) {
    let runs: usize = samples.0[0].iter().map(Vec::len).sum();
    let heads = [
        "loop".to_string(),
        "fmi2DoStep".to_string(),
        format!("fmi2GetReal({})", model.outputs.len()),
        format!("fmi2SetReal({})", model.inputs.len()),
    ];
    println!("\n{}: ns per loop / per call, median (min–max) over {runs} runs [median of each round]\n", model.name);
    println!("| | {} |", heads.join(" | "));
    println!("|---|{}", "---:|".repeat(COLUMNS));
    for (w, way) in WAYS.iter().enumerate() {
        let cells: Vec<String> = (0..COLUMNS)
            .map(|col| {
                let (median, min, max) = stats(&samples.column(w, col));
                let rounds: Vec<String> = samples.0[w].iter().map(|r| format!("{:.1}", stats(&r.iter().map(|t| t[col]).collect::<Vec<_>>()).0)).collect();
                format!("{median:.1} ({min:.1}–{max:.1}) [{}]", rounds.join(", "))
            })
            .collect();
        println!("| {} | {} |", way.label(), cells.join(" | "));
    }
    let row = |label: &str, f: &dyn Fn(usize) -> String| {
        println!("| {label} | {} |", (0..COLUMNS).map(f).collect::<Vec<_>>().join(" | "));
    };
    let (c, so, rust) = (0, 1, 2);
    row(".so / C", &|col| format!("{:.2}", samples.median(so, col) / samples.median(c, col)));
    row("direct Rust / C", &|col| format!("{:.2}", samples.median(rust, col) / samples.median(c, col)));
    row(".so − direct Rust, ns", &|col| format!("{:+.1}", samples.median(so, col) - samples.median(rust, col)));
    for (w, way) in WAYS.iter().enumerate() {
        println!(
            "RESULT model={} impl={} loop_ns={:.3} dostep_ns={:.3} getreal_ns={:.3} setreal_ns={:.3}",
            model.name,
            way.key(),
            samples.median(w, 0),
            samples.median(w, 1),
            samples.median(w, 2),
            samples.median(w, 3)
        );
    }
}

fn bench(o: &Options) -> Result<(), String> {
    let started = Instant::now();
    pin(o.cpu)?;
    let library = Api::open(&o.library)?;
    println!("machine   {}; pinned to core {}", machine(), o.cpu);
    println!("library   {}", o.library.canonicalize().unwrap_or(o.library.clone()).display());
    println!("C         {}, -O2 -falign-functions=64", env!("BENCH_C_COMPILER"));
    // The plant's step has an AVX build, taken where the processor has AVX (same bits).
    let kernel = if aero_models::cpu::avx() { "AVX (this processor has it)" } else { "baseline x86-64 (no AVX here)" };
    println!("Rust      plant step compiled for {kernel}");

    let agreement = Agreement::measure(AGREEMENT_STEPS, Some(library))?;
    println!("{}", agreement.summary());
    agreement.verify()?;

    let plant_inputs = Inputs::fixed(&[8.0, 6.0]);
    let controller_inputs = if o.fixed_inputs {
        Inputs::fixed(&[0.0; 4])
    } else {
        Inputs::per_step(agreement::closed_loop_inputs(o.n)?, 4)
    };
    println!(
        "loop      N = {} x {{fmi2SetReal(inputs); fmi2DoStep(t, {H}); fmi2GetReal(outputs)}}; alone: M = {} fmi2GetReal, M fmi2SetReal, N fmi2DoStep",
        o.n, o.m
    );
    println!(
        "runs      {} per round x {} rounds, a fresh instance per run, implementations interleaved run by run",
        o.runs, o.rounds
    );
    println!(
        "inputs    plant u1 = 8, u2 = 6 V; controller {}",
        if o.fixed_inputs { "measurements fixed at 0" } else { "the plant outputs of its closed loop with the Rust models (precomputed)" }
    );

    let models: [(&Model, &Inputs); 2] = [(&PLANT, &plant_inputs), (&CONTROLLER, &controller_inputs)];
    let mut samples: Vec<Samples> = models.iter().map(|_| Samples(vec![vec![Vec::new(); o.rounds]; WAYS.len()])).collect();
    for round in 0..o.rounds {
        for run_index in 0..o.runs {
            let mut line = format!("round {}/{} run {}/{}:", round + 1, o.rounds, run_index + 1, o.runs);
            for ((model, inputs), s) in models.iter().zip(&mut samples) {
                line += &format!(" {} loop", model.name);
                for (w, way) in WAYS.iter().enumerate() {
                    let t = measure(model, *way, library, inputs, o)?;
                    line += &format!(" {} {:.1}", way.key(), t[0]);
                    s.0[w][round].push(t);
                }
                line += " ns;";
            }
            println!("{}", line.trim_end_matches(';'));
        }
    }
    for ((model, _), s) in models.iter().zip(&samples) {
        report(model, s);
    }
    println!("\ntotal {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn main() {
    let options = match parse(std::env::args().skip(1)) {
        Ok(o) => o,
        Err(e) if e.is_empty() => {
            println!("{USAGE}");
            return;
        }
        Err(e) => {
            eprintln!("{e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    if let Err(e) = bench(&options) {
        eprintln!("aero-fmu-bench: {e}");
        std::process::exit(1);
    }
}
