//! `cargo xtask reproduce-paper`: runs every protocol of `docs/model.md` §8 and writes the figure
//! datasets (CSV), drawings (SVG, PNG), `summary.json` and `REPORT.md`; `--check` compares the
//! numbers with the committed `fixtures/paper/summary.json`.

mod figures;
mod report;
mod runs;
mod schedule;
mod summary;

use std::cmp::Reverse;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};

use figures::{Figure, Writer};
use runs::{PaperScene, Run};
use schedule::{Queue, Span};

/// Options of `reproduce-paper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where to write the figures, `summary.json` and `REPORT.md`.
    #[arg(long, default_value = "target/paper")]
    out: PathBuf,
    /// Regenerate into a temporary directory and compare `summary.json` with the committed
    /// `fixtures/paper/summary.json`; fail with a table of what drifted.
    #[arg(long)]
    check: bool,
    /// Overwrite `fixtures/paper/summary.json` with this run's numbers (on purpose only: say
    /// why in the commit).
    #[arg(long, conflicts_with = "check")]
    bless: bool,
    /// Print when each task (a simulation, a figure's tables, a file) ran, and on which thread.
    #[arg(long)]
    timings: bool,
}

/// Where the time went: the wall time of simulating and drawing, and the time the threads
/// spent in each.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Wall time from the first simulation to the last file (s).
    pub wall_s: f64,
    /// The threads that shared the work.
    pub threads: usize,
    /// Thread time in the simulations (s).
    pub simulate_s: f64,
    /// Thread time building and writing the figures and their datasets (s).
    pub draw_s: f64,
}

/// Priorities of the queue: the simulations first, so that every thread is busy until the
/// last run ends, and the files, queued as their runs end, then run longest first (a file's
/// priority is its estimated cost in µs, far below these); a group's series and tables come
/// before any file, as they queue files.
const SIMULATION: u64 = 1 << 42;
const GROUP: u64 = 1 << 41;

/// The work of a reproduction: the scenes to run, the figure groups to draw from them, and
/// what is done so far.
struct Plan<'a> {
    out: &'a Path,
    scenes: &'a [PaperScene],
    groups: Vec<figures::Group>,
    /// The scenes (indices) each group draws.
    needs: Vec<Vec<usize>>,
    /// How many of its runs each group still waits for.
    waiting: Vec<AtomicUsize>,
    runs: Vec<OnceLock<Run>>,
    drawn: Vec<OnceLock<Vec<Figure>>>,
    finished: AtomicUsize,
}

impl<'a> Plan<'a> {
    fn new(out: &'a Path, scenes: &'a [PaperScene]) -> anyhow::Result<Self> {
        let groups = figures::groups();
        let index = |&(purpose, specimen): &(runs::Purpose, gma_law::Specimen)| {
            let i = scenes.iter().position(|p| p.purpose == purpose && p.specimen == specimen);
            i.with_context(|| format!("no scene for {purpose:?} of {}", specimen.name()))
        };
        let needs: Vec<Vec<usize>> = (groups.iter())
            .map(|g| g.needs.iter().map(index).collect::<anyhow::Result<_>>())
            .collect::<anyhow::Result<_>>()?;
        Ok(Self {
            out,
            scenes,
            waiting: needs.iter().map(|n| AtomicUsize::new(n.len())).collect(),
            runs: scenes.iter().map(|_| OnceLock::new()).collect(),
            drawn: groups.iter().map(|_| OnceLock::new()).collect(),
            groups,
            needs,
            finished: AtomicUsize::new(0),
        })
    }

    /// Queues every simulation, those that complete the most groups first (the two-cycle
    /// runs serve Figs. 11–16), so that there are figures to draw while the last runs end.
    fn start<'s>(&'s self, queue: &Queue<'s>) {
        let groups_of = |i: &usize| self.needs.iter().filter(|n| n.contains(i)).count();
        let mut order: Vec<usize> = (0..self.scenes.len()).collect();
        order.sort_by_key(|i| Reverse(groups_of(i)));
        for i in order {
            let name = self.scenes[i].file_name();
            queue.push(SIMULATION, name, move |queue| self.simulate(i, queue));
        }
    }

    /// Runs scene `i`, then queues the groups that this run completes.
    fn simulate<'s>(&'s self, i: usize, queue: &Queue<'s>) -> anyhow::Result<()> {
        let ps = &self.scenes[i];
        let run = runs::run_one(ps)?;
        let k = self.finished.fetch_add(1, Ordering::Relaxed) + 1;
        let total = self.scenes.len();
        let name = ps.file_name();
        eprintln!("[{k:2}/{total}] {name:<40} {:6} steps {:7.3} s", run.steps, run.seconds);
        self.runs[i].set(run).map_err(|_| anyhow::anyhow!("{name} ran twice"))?;
        for (g, group) in self.groups.iter().enumerate() {
            if self.needs[g].contains(&i) && self.waiting[g].fetch_sub(1, Ordering::AcqRel) == 1 {
                let name = format!("{} series and tables", group.name);
                queue.push(GROUP, name, move |queue| self.draw(g, queue));
            }
        }
        Ok(())
    }

    /// Builds the series and tables of group `g`, whose runs are done, and queues its files.
    fn draw<'s>(&'s self, g: usize, queue: &Queue<'s>) -> anyhow::Result<()> {
        let runs: Vec<&Run> = self.needs[g].iter().filter_map(|&j| self.runs[j].get()).collect();
        let mut w = Writer::new(self.out, queue);
        (self.groups[g].draw)(&mut w, &runs)?;
        self.drawn[g].set(w.into_figures()).ok();
        Ok(())
    }

    /// The runs in the scenes' order and the figures in the paper's, once all is done.
    fn finish(self) -> anyhow::Result<(Vec<Run>, Vec<Figure>)> {
        let runs = self.runs.iter().filter(|r| r.get().is_some()).count();
        let drawn = self.drawn.iter().filter(|d| d.get().is_some()).count();
        if runs != self.runs.len() || drawn != self.drawn.len() {
            let (n, m) = (self.runs.len(), self.drawn.len());
            bail!("only {runs} of {n} runs and {drawn} of {m} figure groups were done");
        }
        let runs = self.runs.into_iter().filter_map(OnceLock::into_inner).collect();
        let figures = self.drawn.into_iter().filter_map(OnceLock::into_inner).flatten().collect();
        Ok((runs, figures))
    }
}

/// The threads to work on: `RAYON_NUM_THREADS` if set, as for the project's other parallel
/// code, else one per core (without starting rayon's pool, which nothing here uses).
fn threads() -> usize {
    let set = std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.parse().ok());
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    set.filter(|&n| n > 0).unwrap_or(cores)
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let root = workspace_root();
    let out = if args.check {
        std::env::temp_dir().join(format!("gma-paper-check-{}", std::process::id()))
    } else if args.out.is_absolute() {
        args.out.clone()
    } else {
        root.join(&args.out)
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;

    let scenes = runs::read_scenes(&root.join("fixtures/scenes"))?;
    let n_theta = scenes[0].grid.n_theta();
    let threads = threads();
    let start = Instant::now();
    // Every figure group is drawn as soon as its runs are done, on the same threads.
    let plan = Plan::new(&out, &scenes)?;
    let spans = Queue::run(threads, |queue| plan.start(queue))?;
    let (all, figures) = plan.finish()?;
    let wall_s = start.elapsed().as_secs_f64();
    let simulate_s: f64 = all.iter().map(|r| r.seconds).sum();
    let busy_s: f64 = spans.iter().map(|s| (s.end - s.start).as_secs_f64()).sum();
    let timing = Timing { wall_s, threads, simulate_s, draw_s: (busy_s - simulate_s).max(0.0) };
    if args.timings {
        print_timings(&spans);
    }
    let summary = summary::summary(&all, n_theta, wall_s);
    gma_report::write_json(out.join("summary.json"), &summary)?;
    report::write(&out, &all, &figures, timing)?;
    eprintln!(
        "{} figures in {}: {:.2} s on {} thread{} (simulations {:.2} s, drawing {:.2} s of \
         thread time)",
        figures.len(),
        out.display(),
        timing.wall_s,
        timing.threads,
        if timing.threads == 1 { "" } else { "s" },
        timing.simulate_s,
        timing.draw_s
    );

    let fixture = root.join("fixtures/paper/summary.json");
    if args.bless {
        gma_report::write_json(&fixture, &summary)?;
        eprintln!("wrote {}", fixture.display());
    }
    if args.check {
        let drift = summary::compare(&summary, &fixture)?;
        std::fs::remove_dir_all(&out).ok();
        if !drift.is_empty() {
            eprintln!("| key | committed | now | relative change |\n|---|---|---|---|");
            for line in &drift {
                eprintln!("{line}");
            }
            bail!(
                "{} numbers of summary.json drifted from {}; if the change is intended, run \
                 `cargo xtask reproduce-paper --bless` and say why in the commit",
                drift.len(),
                fixture.display()
            );
        }
        eprintln!("summary.json agrees with {}", fixture.display());
    }
    Ok(())
}

/// Prints the tasks in the order they started: thread, start, end and duration (ms), name;
/// then each thread's busy time.
fn print_timings(spans: &[Span]) {
    let mut spans: Vec<&Span> = spans.iter().collect();
    spans.sort_by_key(|s| s.start);
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    eprintln!("thread  start_ms  end_ms  ms  task");
    for s in &spans {
        let (a, b) = (ms(s.start), ms(s.end));
        eprintln!("{:6}  {a:8.1}  {b:6.1}  {:5.1}  {}", s.thread, b - a, s.name);
    }
    let threads = spans.iter().map(|s| s.thread + 1).max().unwrap_or(0);
    for t in 0..threads {
        let mine = spans.iter().filter(|s| s.thread == t);
        let busy: f64 = mine.clone().map(|s| ms(s.end - s.start)).sum();
        let last = mine.map(|s| ms(s.end)).fold(0.0, f64::max);
        eprintln!("thread {t}: busy {busy:.1} ms, last task ended at {last:.1} ms");
    }
}
