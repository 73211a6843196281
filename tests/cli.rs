//! End-to-end tests of the `apprentice` binary and the file formats (docs/formats.md): round trips,
//! rejection of every kind of bad input with exit status 1 and exactly one stderr line, the
//! agreement of `solve` with `evaluate` within the reported bounds, reproducible generation,
//! and the exit-status policy. `.npz` fixtures are built here with the `zip` and `npyz`
//! crates (numpy is not assumed), including corrupted ones.

use std::ffi::OsStr;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use apprentice::envs::Garnet;
use apprentice::io::{self, mdp_json, ActionNames, MdpFile, SolutionFile};
use npyz::WriterBuilder;
use zip::write::SimpleFileOptions;
use zip::CompressionMethod;

const BIN: &str = env!("CARGO_BIN_EXE_apprentice");

/// The example model of docs/formats.md, verbatim.
const EXAMPLE: &str = r#"{
  "format": "apprentice.mdp/1",
  "states": 3,
  "actions": 2,
  "discount": 0.9,
  "horizon": null,
  "transitions": [[[1, 0.5], [2, 0.5]], [[0, 1.0]],
                  [[1, 1.0]], [[2, 1.0]],
                  [[2, 1.0]], [[0, 0.25], [2, 0.75]]],
  "rewards": [0.0, 1.0, 0.5, 0.0, 1.0, 0.0],
  "initial": [1.0, 0.0, 0.0],
  "features": [[1, 0], [0, 1], [1, 1]]
}"#;

/// The CSR arrays of [`EXAMPLE`], written out by hand from its `transitions` list.
const EX_INDPTR: [u32; 7] = [0, 2, 3, 4, 5, 6, 8];
const EX_INDICES: [u32; 8] = [1, 2, 0, 1, 2, 2, 0, 2];
const EX_DATA: [f64; 8] = [0.5, 0.5, 1.0, 1.0, 1.0, 1.0, 0.25, 0.75];
const EX_REWARDS: [f64; 6] = [0.0, 1.0, 0.5, 0.0, 1.0, 0.0];

/// Two states, two actions: in state 0, action 0 stays (reward 0) and action 1 moves to the
/// absorbing state 1, which pays 1 per step; γ = 0.9. By the Bellman equation
/// V*(1) = 1/(1 − 0.9) = 10 and V*(0) = max(0.9·V*(0), 0.9·10) = 9, with π*(0) = 1.
const TWO_STATE: &str = r#"{
  "format": "apprentice.mdp/1", "states": 2, "actions": 2, "discount": 0.9,
  "transitions": [[[0, 1]], [[1, 1]], [[1, 1]], [[1, 1]]],
  "state_rewards": [0, 1]
}"#;

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn run_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output) {
    assert!(o.status.success(), "failed: {}", stderr(o));
}

/// Exit status 1, exactly one line on stderr starting with `error: `, containing every
/// needle, and no panic text.
fn assert_one_line_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "status for stderr {e:?}");
    assert_eq!(e.lines().count(), 1, "not one line: {e:?}");
    assert!(e.ends_with('\n') && e.starts_with("error: "), "{e:?}");
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e:?}"
    );
    for n in needles {
        assert!(e.contains(n), "{e:?} lacks {n:?}");
    }
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).expect("stdout is JSON")
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Scenario helpers: runs that must succeed or fail with one line, and a world on disk (model,
// solution, demonstrations) built by the binary itself, so that each test reads as its scenario.

/// Runs the binary with `args`, checks that it succeeded, and returns its output.
fn run_ok(args: &[&str]) -> Output {
    let o = run(args);
    assert_ok(&o);
    o
}

/// Runs the binary with `args` and checks [`assert_one_line_error`] with `needles`; returns
/// the error line.
fn run_err(args: &[&str], needles: &[&str]) -> String {
    let o = run(args);
    assert_one_line_error(&o, needles);
    stderr(&o)
}

/// The JSON document a successful run writes on standard output.
fn run_json(args: &[&str]) -> serde_json::Value {
    json(&run_ok(args))
}

/// The JSON document in `path`.
fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).expect("the file is JSON")
}

/// A method diagnostic of a reward document (`apprentice.reward/1` keeps them under
/// `"diagnostics"`; docs/formats.md).
fn diag<'a>(reward: &'a serde_json::Value, key: &str) -> &'a serde_json::Value {
    &reward["diagnostics"][key]
}

/// A model file in a scratch directory, with the files derived from it: its solution
/// ([`World::solved`]) and demonstrations sampled from that solution ([`World::sampled`]).
/// Paths are strings, to be passed as arguments as they are.
struct World {
    dir: PathBuf,
    /// The model file.
    mdp: String,
    /// The solution file (written by [`World::solved`]).
    sol: String,
    /// The demonstrations file (written by [`World::sampled`]).
    demos: String,
}

impl World {
    fn at(dir: &Path, mdp: PathBuf) -> World {
        let stem = mdp.file_stem().unwrap().to_str().unwrap().to_owned();
        let path = |name: String| dir.join(name).to_str().unwrap().to_owned();
        World {
            dir: dir.to_owned(),
            mdp: mdp.to_str().unwrap().to_owned(),
            sol: path(format!("{stem}-sol.json")),
            demos: path(format!("{stem}.demos")),
        }
    }

    /// `apprentice env WORLD ARGS... --out DIR/WORLD.json`.
    fn env(dir: &Path, world: &[&str]) -> World {
        World::env_as(dir, world[0], world)
    }

    /// [`World::env`] writing the model as `DIR/NAME.json`.
    fn env_as(dir: &Path, name: &str, world: &[&str]) -> World {
        let w = World::at(dir, dir.join(format!("{name}.json")));
        let mut args = vec!["env"];
        args.extend(world);
        args.extend(["--out", &w.mdp]);
        run_ok(&args);
        w
    }

    /// A model written from JSON text as `DIR/NAME`.
    fn json(dir: &Path, name: &str, text: &str) -> World {
        World::at(dir, write(dir, name, text))
    }

    /// `apprentice solve MDP EXTRA... --out SOL`.
    fn solved(self, extra: &[&str]) -> World {
        let mut args = vec!["solve", &self.mdp];
        args.extend(extra);
        args.extend(["--out", &self.sol]);
        run_ok(&args);
        self
    }

    /// `apprentice sample MDP --policy SOL --episodes N --length L --seed SEED --out DEMOS`.
    fn sampled(self, episodes: usize, length: usize, seed: u64) -> World {
        let seed = seed.to_string();
        self.sampled_with(episodes, length, &["--seed", &seed])
    }

    /// [`World::sampled`] with other options instead of the seed.
    fn sampled_with(self, episodes: usize, length: usize, extra: &[&str]) -> World {
        let (e, l) = (episodes.to_string(), length.to_string());
        let mut args = vec![
            "sample",
            &self.mdp,
            "--policy",
            &self.sol,
            "--episodes",
            &e,
            "--length",
            &l,
        ];
        args.extend(extra);
        args.extend(["--out", &self.demos]);
        run_ok(&args);
        self
    }

    /// A path in the world's directory.
    fn file(&self, name: &str) -> String {
        self.dir.join(name).to_str().unwrap().to_owned()
    }
}

// ---------------------------------------------------------------------------------------------
// .npz fixtures

fn npy<T: npyz::AutoSerialize>(shape: &[u64], data: impl IntoIterator<Item = T>) -> Vec<u8> {
    let mut buf = Vec::new();
    let mut w = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buf)
        .begin_nd()
        .unwrap();
    w.extend(data).unwrap();
    w.finish().unwrap();
    buf
}

fn f64s(data: &[f64]) -> Vec<u8> {
    npy(&[data.len() as u64], data.iter().copied())
}

fn scalar_f64(x: f64) -> Vec<u8> {
    npy(&[], [x])
}

fn scalar_i64(x: i64) -> Vec<u8> {
    npy(&[], [x])
}

/// The arrays of [`EXAMPLE`] (without `initial`/`features`), as `numpy.savez` would store them
/// from a scipy CSR matrix: int32 index arrays, float64 data, 0-d scalars.
fn example_members() -> Vec<(String, Vec<u8>)> {
    vec![
        (
            "indptr".into(),
            npy(&[7], EX_INDPTR.iter().map(|&x| x as i32)),
        ),
        (
            "indices".into(),
            npy(&[8], EX_INDICES.iter().map(|&x| x as i32)),
        ),
        ("data".into(), f64s(&EX_DATA)),
        ("rewards".into(), f64s(&EX_REWARDS)),
        ("discount".into(), scalar_f64(0.9)),
        ("n_states".into(), scalar_i64(3)),
        ("n_actions".into(), scalar_i64(2)),
    ]
}

fn set(members: &mut Vec<(String, Vec<u8>)>, name: &str, bytes: Vec<u8>) {
    members.retain(|(n, _)| n != name);
    members.push((name.into(), bytes));
}

fn remove(members: &mut Vec<(String, Vec<u8>)>, name: &str) {
    members.retain(|(n, _)| n != name);
}

fn zip_bytes(members: &[(String, Vec<u8>)], method: CompressionMethod) -> Vec<u8> {
    let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, bytes) in members {
        z.start_file(
            format!("{name}.npy"),
            SimpleFileOptions::default().compression_method(method),
        )
        .unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap().into_inner()
}

fn stored(members: &[(String, Vec<u8>)]) -> Vec<u8> {
    zip_bytes(members, CompressionMethod::Stored)
}

fn assert_is_example(f: &MdpFile) {
    let (rp, ci, v) = f.mdp.csr();
    assert_eq!(rp, &EX_INDPTR);
    assert_eq!(ci, &EX_INDICES);
    assert_eq!(v, &EX_DATA);
    assert_eq!(f.mdp.rewards(), &EX_REWARDS);
    assert_eq!((f.mdp.n_states(), f.mdp.uniform_actions()), (3, Some(2)));
    assert_eq!((f.mdp.discount(), f.mdp.horizon()), (0.9, None));
}

// ---------------------------------------------------------------------------------------------
// Round trips

/// The docs/formats.md JSON example reads to the CSR arrays written by hand from its text, and so
/// do the same arrays in `.npz` archives: stored and deflated, int32 and int64 indices.
#[test]
fn formats_example_reads_identically_from_json_and_npz() {
    let dir = scratch("example");
    let j = io::read_mdp(write(&dir, "ex.json", EXAMPLE)).unwrap();
    assert_is_example(&j);
    assert_eq!(j.mdp.initial(), &[1.0, 0.0, 0.0]);
    assert_eq!(
        j.mdp.features().unwrap().data(),
        &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    );

    let members = example_members();
    let a = io::read_mdp(write(&dir, "stored.npz", stored(&members))).unwrap();
    assert_is_example(&a);
    let b = write(
        &dir,
        "deflated.npz",
        zip_bytes(&members, CompressionMethod::Deflated),
    );
    assert_is_example(&io::read_mdp(b).unwrap());

    let mut wide = example_members();
    set(
        &mut wide,
        "indptr",
        npy(&[7], EX_INDPTR.iter().map(|&x| i64::from(x))),
    );
    set(
        &mut wide,
        "indices",
        npy(&[8], EX_INDICES.iter().map(|&x| i64::from(x))),
    );
    assert_is_example(&io::read_mdp(write(&dir, "wide.npz", stored(&wide))).unwrap());

    // Optional arrays: initial, a C-order 2-D feature map, per-state rewards.
    let mut extra = example_members();
    set(&mut extra, "initial", f64s(&[1.0, 0.0, 0.0]));
    set(
        &mut extra,
        "features",
        npy(&[3, 2], [1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
    );
    let e = io::read_mdp(write(&dir, "extra.npz", stored(&extra))).unwrap();
    assert_eq!(e.mdp.initial(), j.mdp.initial());
    assert_eq!(e.mdp.features(), j.mdp.features());
    // The same feature map stored in Fortran (column-major) order, as numpy writes a
    // transposed array: columns (1, 0, 1) and (0, 1, 1).
    let mut fortran = Vec::new();
    {
        let mut w = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .order(npyz::Order::Fortran)
            .shape(&[3, 2])
            .writer(&mut fortran)
            .begin_nd()
            .unwrap();
        w.extend([1.0, 0.0, 1.0, 0.0, 1.0, 1.0]).unwrap();
        w.finish().unwrap();
    }
    set(&mut extra, "features", fortran);
    let e = io::read_mdp(write(&dir, "fortran.npz", stored(&extra))).unwrap();
    assert_eq!(e.mdp.features(), j.mdp.features());
    remove(&mut extra, "rewards");
    set(&mut extra, "state_rewards", f64s(&[1.0, 2.0, 3.0]));
    let s = io::read_mdp(write(&dir, "state_rewards.npz", stored(&extra))).unwrap();
    assert_eq!(s.mdp.rewards(), &[1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
}

/// JSON → model → JSON gives the identical model (every array bit for bit, names kept), and
/// writing the re-read model gives the same text again.
#[test]
fn json_round_trip_is_identical() {
    let dir = scratch("json-rt");
    let named = EXAMPLE.replace(
        "\"features\"",
        "\"state_names\": [\"a\", \"b\", \"c\\\"quoted\\\"\"], \"action_names\": [\"left\", \"right\"], \"features\"",
    );
    let first = io::read_mdp(write(&dir, "in.json", named)).unwrap();
    let out1 = dir.join("out1.json");
    io::write_mdp(&out1, &first).unwrap();
    let second = io::read_mdp(&out1).unwrap();
    assert_is_example(&second);
    assert_eq!(second.mdp.initial(), first.mdp.initial());
    assert_eq!(second.mdp.features(), first.mdp.features());
    assert_eq!(second.state_names.as_ref().unwrap()[2], "c\"quoted\"");
    assert_eq!(
        second.action_names,
        Some(ActionNames::Shared(vec!["left".into(), "right".into()]))
    );
    let out2 = dir.join("out2.json");
    io::write_mdp(&out2, &second).unwrap();
    assert_eq!(std::fs::read(&out1).unwrap(), std::fs::read(&out2).unwrap());
}

/// `env garnet` writes the generator's model: the `.json` and `.npz` files read back to CSR
/// arrays, rewards and discount identical (bit for bit) to the library's `Garnet` with the same
/// parameters, and an `.npz` written by the library reads back identically too.
#[test]
fn npz_and_json_round_trips_keep_the_csr_arrays() {
    let dir = scratch("npz-rt");
    let truth = Garnet::new(40, 3, 4)
        .discount(0.95)
        .seed(5)
        .local(6)
        .build()
        .unwrap();
    for name in ["g.json", "g.npz"] {
        let p = dir.join(name);
        assert_ok(&run([
            "env",
            "garnet",
            "--states",
            "40",
            "--actions",
            "3",
            "--branching",
            "4",
            "--discount",
            "0.95",
            "--seed",
            "5",
            "--local",
            "6",
            "--out",
        ]
        .iter()
        .map(OsStr::new)
        .chain([p.as_os_str()])));
        let f = io::read_mdp(&p).unwrap();
        assert_eq!(f.mdp.csr(), truth.csr(), "{name}");
        assert_eq!(f.mdp.rewards(), truth.rewards(), "{name}");
        assert_eq!(f.mdp.initial(), truth.initial(), "{name}");
        assert_eq!(f.mdp.discount(), 0.95);
    }
    // Library writer → reader, with per-state actions, a horizon, features and names.
    let m = mdp_json::from_slice(
        br#"{"format": "apprentice.mdp/1", "states": 3, "actions_per_state": [1, 2, 1],
             "discount": 1.0, "horizon": 7,
             "transitions": [[[1, 0.25], [2, 0.75]], [[0, 1]], [[2, 1]], [[2, 1]]],
             "rewards": [1, 2, 3, 4], "initial": [0.5, 0.5, 0],
             "features": [[1, 2], [3, 4], [5, 6]], "state_names": ["x", "y", "z"],
             "action_names": [["go"], ["stay", "jump"], ["rest"]]}"#,
    )
    .unwrap();
    let p = dir.join("lib.npz");
    io::write_mdp(&p, &m).unwrap();
    let back = io::read_mdp(&p).unwrap();
    assert_eq!(back.mdp.csr(), m.mdp.csr());
    assert_eq!(back.mdp.offsets(), &[0, 1, 3, 4]);
    assert_eq!(back.mdp.rewards(), &[1.0, 2.0, 3.0, 4.0]);
    assert_eq!((back.mdp.discount(), back.mdp.horizon()), (1.0, Some(7)));
    assert_eq!(back.mdp.initial(), &[0.5, 0.5, 0.0]);
    assert_eq!(back.mdp.features(), m.mdp.features());
    assert_eq!(
        (back.state_names, back.action_names),
        (m.state_names, m.action_names)
    );
}

/// Garnet generation is reproducible: the same seed gives byte-identical files (JSON and
/// npz), another seed gives a different model.
#[test]
fn garnet_is_reproducible_by_seed() {
    let dir = scratch("seed");
    let gen = |seed: &str, name: &str| {
        let p = dir.join(name);
        assert_ok(&run([
            "env",
            "garnet",
            "--states",
            "30",
            "--actions",
            "2",
            "--branching",
            "3",
            "--seed",
            seed,
            "--out",
        ]
        .iter()
        .map(OsStr::new)
        .chain([p.as_os_str()])));
        std::fs::read(p).unwrap()
    };
    assert_eq!(gen("7", "a.json"), gen("7", "b.json"));
    assert_eq!(gen("7", "a.npz"), gen("7", "b.npz"));
    assert_ne!(gen("7", "c.json"), gen("8", "d.json"));
}

/// `solve --out` writes a solution that the library reads back; writing that again and
/// reading it gives the same document; its fields are consistent (lengths, `lower − bound ≤
/// values ≤ upper + bound`, which follows from `L ≤ V* ≤ U` and `‖values − V*‖ ≤ bound`).
#[test]
fn solution_round_trip() {
    let dir = scratch("solution-rt");
    let w = World::json(&dir, "ex.json", EXAMPLE).solved(&["--method", "vi"]);
    let sol = &w.sol;
    let s = io::read_solution(sol).unwrap();
    assert_eq!(s.method.as_deref(), Some("vi"));
    let (v, lo, up) = (
        s.values.clone().unwrap(),
        s.lower.clone().unwrap(),
        s.upper.clone().unwrap(),
    );
    let b = s.bound.unwrap();
    assert_eq!((v.len(), s.policy.as_ref().unwrap().len()), (3, 3));
    for i in 0..3 {
        assert!(lo[i] - b <= v[i] && v[i] <= up[i] + b, "state {i}");
    }
    assert!(b <= 1e-8, "bound {b} above the default tolerance");
    let again = dir.join("again.json");
    io::write_output(&again, |w| io::write_solution(w, &s)).unwrap();
    assert_eq!(io::read_solution(&again).unwrap(), s);
    let raw = read_json(sol);
    assert_eq!(raw["format"], "apprentice.solution/1");
    assert_eq!(raw["certificate"], "bound");
    assert_eq!(raw["termination"], "converged");
}

// ---------------------------------------------------------------------------------------------
// Solving and evaluating

/// Every method finds the closed-form V* = (9, 10) and π*(0) = 1 of [`TWO_STATE`] within its
/// own reported bound (solution printed on standard output).
#[test]
fn methods_find_the_closed_form_values() {
    let dir = scratch("closed-form");
    let w = World::json(&dir, "two.json", TWO_STATE);
    for method in ["vi", "gs", "pi", "mpi", "lp"] {
        let s = run_json(&["solve", &w.mdp, "--method", method]);
        let v = floats(&s["values"]);
        let b = s["bound"].as_f64().unwrap();
        assert!(
            (v[0] - 9.0).abs() <= b + 1e-12 && (v[1] - 10.0).abs() <= b + 1e-12,
            "{method}: {v:?} ± {b}"
        );
        assert_eq!(s["policy"][0], 1, "{method}");
        assert_eq!(s["method"], method);
    }
}

/// On a Garnet model, `evaluate` of each method's greedy policy agrees with the method's
/// values within the reported bounds: `|values − V^π| ≤ bound + policy_loss_bound +
/// eval_bound`, by the triangle inequality through `V*` (with `0 ≤ V* − V^π ≤
/// policy_loss_bound`). The objective is `ρᵀV` with the uniform `ρ` of a Garnet model.
#[test]
fn solve_agrees_with_evaluate_within_bounds() {
    let dir = scratch("solve-eval");
    let model = World::env_as(
        &dir,
        "g",
        &[
            "garnet",
            "--states",
            "60",
            "--actions",
            "3",
            "--branching",
            "4",
            "--discount",
            "0.9",
            "--seed",
            "11",
        ],
    )
    .mdp;
    for method in ["vi", "gs", "pi", "mpi"] {
        let sol = dir.join(format!("{method}.json"));
        let sol = sol.to_str().unwrap();
        run_ok(&["solve", &model, "--method", method, "--out", sol]);
        let s = io::read_solution(sol).unwrap();
        let e = run_json(&["evaluate", &model, "--policy", sol]);
        assert_eq!(e["format"], "apprentice.evaluation/1");
        assert_eq!(e["policy_kind"], "deterministic");
        let ve = floats(&e["values"]);
        let eb = e["bound"].as_f64().unwrap();
        let slack = s.bound.unwrap() + s.policy_loss_bound.unwrap() + eb;
        let values = s.values.as_ref().unwrap();
        for (i, (a, b)) in values.iter().zip(&ve).enumerate() {
            assert!(
                (a - b).abs() <= slack + 1e-12,
                "{method}, state {i}: {a} vs {b} (slack {slack})"
            );
        }
        let j = e["objective"].as_f64().unwrap();
        let mean = ve.iter().sum::<f64>() / ve.len() as f64;
        assert!(
            (j - mean).abs() <= 1e-12 * mean.abs().max(1.0),
            "{j} vs {mean}"
        );
    }
}

/// `evaluate` uses `policy_probs` when given: on [`TWO_STATE`] with π(·|0) = (½, ½) and
/// π(·|1) = (1, 0), V(1) = 10 and V(0) = 0.45·V(0) + 0.45·10, so V(0) = 4.5/0.55; the objective
/// with the uniform initial distribution is their mean. The solution comes from standard input.
#[test]
fn evaluate_stochastic_policy_from_stdin() {
    let dir = scratch("eval-probs");
    let model = write(&dir, "two.json", TWO_STATE);
    let sol = br#"{"format": "apprentice.solution/1", "policy_probs": [[0.5, 0.5], [1, 0]]}"#;
    let o = run_stdin(&["evaluate", model.to_str().unwrap(), "--policy", "-"], sol);
    assert_ok(&o);
    let e = json(&o);
    assert_eq!(e["policy_kind"], "stochastic");
    let v = floats(&e["values"]);
    let b = e["bound"].as_f64().unwrap();
    let v0 = 4.5 / 0.55;
    assert!(
        (v[0] - v0).abs() <= b + 1e-12 && (v[1] - 10.0).abs() <= b + 1e-12,
        "{v:?}"
    );
    assert!((e["objective"].as_f64().unwrap() - (v0 + 10.0) / 2.0).abs() <= b + 1e-12);
}

/// Policies that do not fit the model are rejected with one line naming the problem.
#[test]
fn evaluate_rejects_mismatched_policies() {
    let dir = scratch("eval-bad");
    let model = write(&dir, "ex.json", EXAMPLE);
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"format": "apprentice.solution/1", "policy": [0, 1]}"#,
            &["p.json", "policy has 2 states, the model has 3"],
        ),
        (
            r#"{"format": "apprentice.solution/1", "policy": [0, 5, 1]}"#,
            &["action 5 in state 1"],
        ),
        (
            r#"{"format": "apprentice.solution/1", "policy_probs": [[1, 0], [0.5, 0.4], [0, 1]]}"#,
            &["state 1", "sum to 0.9"],
        ),
        (
            r#"{"format": "apprentice.solution/1", "values": [1, 2, 3]}"#,
            &["missing field `policy`"],
        ),
        (
            r#"{"format": "apprentice.mdp/1", "policy": [0, 0, 0]}"#,
            &["`format`", "apprentice.solution/1"],
        ),
        (
            r#"{"format": "apprentice.solution/1", "policy": [0, 0, 0], "extra": 1}"#,
            &["unknown field `extra`"],
        ),
    ];
    for (text, needles) in cases {
        let p = write(&dir, "p.json", text);
        run_err(
            &[
                "evaluate",
                model.to_str().unwrap(),
                "--policy",
                p.to_str().unwrap(),
            ],
            needles,
        );
    }
}

/// A finite-horizon model (γ = 1 with a horizon) is valid input, but the discounted solvers
/// cannot solve it: exit 1 with one line saying why.
#[test]
fn discounted_solvers_reject_finite_horizon_models() {
    let dir = scratch("horizon");
    let m = write(
        &dir,
        "h.json",
        TWO_STATE.replace("\"discount\": 0.9", "\"discount\": 1.0, \"horizon\": 5"),
    );
    for method in ["vi", "pi"] {
        run_err(
            &["solve", m.to_str().unwrap(), "--method", method],
            &["h.json", "discount below 1"],
        );
    }
}

/// `compare` prints one row per method (pi, vi, gs, mpi, lp), the iterative ones with a
/// certified bound below the requested tolerance (the LP's accuracy is the interior point's,
/// so only its disagreement is checked), and a disagreement with PI no larger than the two
/// bounds together (triangle inequality through V*; 2 % allowance for the table's 3-digit
/// rounding).
#[test]
fn compare_prints_every_method() {
    let o = run([
        "compare",
        "--states",
        "300",
        "--discount",
        "0.95",
        "--tolerance",
        "1e-7",
    ]);
    assert_ok(&o);
    let text = String::from_utf8(o.stdout).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(2)
        .map(|l| l.split_whitespace().collect())
        .collect();
    let names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(names, ["pi", "vi", "gs", "mpi", "lp"], "{text}");
    let pi_bound: f64 = rows[0][3].parse().unwrap();
    for r in &rows {
        let bound: f64 = r[3].parse().unwrap();
        let diff: f64 = r[5].parse().unwrap();
        assert!(r[0] == "lp" || bound <= 1e-7, "{r:?}");
        assert!(diff <= 1.02 * (bound + pi_bound), "{r:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input: JSON

/// Every kind of bad JSON model fails with status 1 and one stderr line naming the file, the
/// field and (where it applies) the row, state and action. Expected texts: the builder's and
/// the reader's messages for the defect planted in [`EXAMPLE`].
#[test]
fn bad_json_models_fail_with_one_line() {
    let dir = scratch("bad-json");
    let half = &EXAMPLE[..EXAMPLE.len() / 2];
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "missing format",
            EXAMPLE.replace("\"format\": \"apprentice.mdp/1\",", ""),
            vec!["missing field `format`"],
        ),
        (
            "wrong format",
            EXAMPLE.replace("apprentice.mdp/1", "apprentice.mdp/2"),
            vec![
                "`format`",
                "\"apprentice.mdp/2\", expected \"apprentice.mdp/1\"",
            ],
        ),
        (
            "solution as model",
            r#"{"format": "apprentice.solution/1", "policy": [0]}"#.into(),
            vec!["`format`", "apprentice.solution/1"],
        ),
        (
            "truncated",
            half.into(),
            vec!["truncated JSON: the text ends inside `transitions`"],
        ),
        ("empty", String::new(), vec!["truncated or empty JSON"]),
        (
            "malformed",
            EXAMPLE.replace("\"states\": 3,", "\"states\": 3"),
            vec!["malformed JSON", "line 4"],
        ),
        (
            "NaN literal",
            EXAMPLE.replace("[[0, 1.0]]", "[[0, NaN]]"),
            vec!["malformed JSON in `transitions`[1][0]"],
        ),
        (
            "not an object",
            "[1, 2, 3]".into(),
            vec!["expected a JSON object"],
        ),
        (
            "overflowing sizes",
            EXAMPLE.replace("\"actions\": 2", "\"actions\": 9223372036854775809"),
            vec!["`states` × `actions` = 3 × 9223372036854775809 overflows"],
        ),
        (
            "overflowing action counts",
            EXAMPLE.replace(
                "\"actions\": 2",
                "\"actions_per_state\": [2, 18446744073709551615, 2]",
            ),
            vec!["`actions_per_state`", "sum to more"],
        ),
        (
            "unknown field",
            EXAMPLE.replace("\"discount\"", "\"gamma\": 0.9, \"discount\""),
            vec!["unknown field `gamma`"],
        ),
        (
            "duplicate field",
            EXAMPLE.replace("\"actions\": 2,", "\"actions\": 2, \"states\": 3,"),
            vec!["duplicate field `states`"],
        ),
        (
            "rewards length",
            EXAMPLE.replace(
                "[0.0, 1.0, 0.5, 0.0, 1.0, 0.0]",
                "[0.0, 1.0, 0.5, 0.0, 1.0]",
            ),
            vec!["`rewards` has length 5, expected 6"],
        ),
        (
            "claimed size",
            EXAMPLE.replace("\"actions\": 2", "\"actions\": 1"),
            vec!["`transitions` has length 6, expected 3"],
        ),
        (
            "claimed size, huge",
            EXAMPLE.replace("\"states\": 3", "\"states\": 4000000000000"),
            vec!["`transitions` has length 6, expected 8000000000000"],
        ),
        (
            "row sum",
            EXAMPLE.replace("[[0, 1.0]]", "[[0, 0.9]]"),
            vec!["row 1 (state 0, action 1): probabilities sum to 0.9"],
        ),
        (
            "negative probability",
            EXAMPLE.replace("[[1, 0.5], [2, 0.5]]", "[[1, -0.5], [2, 1.5]]"),
            vec!["row 0 (state 0, action 0)", "-0.5"],
        ),
        (
            "probability above 1",
            EXAMPLE.replace("[[1, 0.5], [2, 0.5]]", "[[1, 1.5]]"),
            vec!["row 0 (state 0, action 0)", "1.5"],
        ),
        (
            "index out of range",
            EXAMPLE.replace("[[0, 0.25]", "[[99, 0.25]"),
            vec!["row 5 (state 2, action 1): next state 99 is out of range 0..3"],
        ),
        (
            "negative index",
            EXAMPLE.replace("[[0, 0.25]", "[[-1, 0.25]"),
            vec!["`transitions`[5][0]: next state -1 is negative"],
        ),
        (
            "fractional index",
            EXAMPLE.replace("[[0, 0.25]", "[[1.5, 0.25]"),
            vec!["`transitions`[5][0]", "must be a non-negative integer"],
        ),
        (
            "bad entry",
            EXAMPLE.replace("[[0, 0.25]", "[[0]"),
            vec!["`transitions`[5][0]", "the probability is missing"],
        ),
        (
            "discount 1",
            EXAMPLE.replace("\"discount\": 0.9", "\"discount\": 1.0"),
            vec!["discount 1 is not in [0, 1)"],
        ),
        (
            "discount type",
            EXAMPLE.replace("\"discount\": 0.9", "\"discount\": \"0.9\""),
            vec!["`discount`: invalid type: string"],
        ),
        (
            "missing transitions",
            EXAMPLE.replace("\"transitions\"", "\"transitions_\""),
            vec!["unknown field `transitions_`"],
        ),
        (
            "missing discount",
            EXAMPLE.replace("\"discount\": 0.9,", ""),
            vec!["`discount` is required"],
        ),
        (
            "missing states",
            EXAMPLE.replace("\"states\": 3,", ""),
            vec!["missing field `states`"],
        ),
        (
            "missing rewards",
            EXAMPLE.replace("\"rewards\": [0.0, 1.0, 0.5, 0.0, 1.0, 0.0],", ""),
            vec!["missing field `rewards` (or `state_rewards`)"],
        ),
        (
            "both action forms",
            EXAMPLE.replace(
                "\"actions\": 2",
                "\"actions\": 2, \"actions_per_state\": [2, 2, 2]",
            ),
            vec!["not both"],
        ),
        (
            "negative count",
            EXAMPLE.replace("\"actions\": 2", "\"actions\": -2"),
            vec!["`actions`: number of actions -2 is negative"],
        ),
        (
            "initial sum",
            EXAMPLE.replace("[1.0, 0.0, 0.0]", "[0.5, 0.0, 0.0]"),
            vec!["initial distribution", "sums to 0.5"],
        ),
        (
            "ragged features",
            EXAMPLE.replace("[0, 1], [1, 1]]", "[0], [1, 1]]"),
            vec!["features", "state 1 has 1 features"],
        ),
        (
            "names length",
            EXAMPLE.replace(
                "\"features\"",
                "\"state_names\": [\"a\", \"b\"], \"features\"",
            ),
            vec!["`state_names` has length 2, expected 3"],
        ),
        (
            "horizon zero",
            EXAMPLE.replace("\"horizon\": null", "\"horizon\": 0"),
            vec!["horizon must be a positive integer"],
        ),
    ];
    for (what, text, needles) in cases {
        let p = write(&dir, "bad.json", &text);
        let o = run([OsStr::new("solve"), p.as_os_str()]);
        let mut all = vec!["bad.json: "];
        all.extend(needles.iter().copied());
        eprintln!("case: {what}");
        assert_one_line_error(&o, &all);
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input: npz

/// Every kind of bad `.npz` model fails with status 1 and one stderr line naming the array
/// and (where it applies) the row, state and action: corrupted archives, wrong dtypes, wrong
/// lengths, claimed sizes that do not match the data, NaN and out-of-range probabilities,
/// index 99 in a 3-state model, a negative int64 index, missing and unknown arrays.
#[test]
fn bad_npz_models_fail_with_one_line() {
    let dir = scratch("bad-npz");
    let good = stored(&example_members());
    let with = |name: &str, bytes: Vec<u8>| {
        let mut m = example_members();
        set(&mut m, name, bytes);
        stored(&m)
    };
    let without = |name: &str| {
        let mut m = example_members();
        remove(&mut m, name);
        stored(&m)
    };
    let data_with = |k: usize, x: f64| {
        let mut d = EX_DATA;
        d[k] = x;
        with("data", f64s(&d))
    };
    // The stored `data` member with 0.75 replaced by 0.5 in place: the CRC no longer matches.
    let mut corrupt = good.clone();
    let pat = 0.75f64.to_le_bytes();
    let at = corrupt
        .windows(8)
        .position(|w| w == pat)
        .expect("0.75 is stored");
    corrupt[at..at + 8].copy_from_slice(&0.5f64.to_le_bytes());
    // A `data` member that ends one element early.
    let mut short = f64s(&EX_DATA);
    short.truncate(short.len() - 8);
    let mut neg = EX_INDICES.map(i64::from);
    neg[6] = -1;
    let mut big = EX_INDICES.map(|x| x as i32);
    big[6] = 99;

    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "truncated archive",
            good[..good.len() / 2].to_vec(),
            vec!["not a readable .npz (zip) archive"],
        ),
        (
            "not an archive",
            EXAMPLE.as_bytes().to_vec(),
            vec!["not a readable .npz (zip) archive"],
        ),
        (
            "bad checksum",
            corrupt,
            vec!["`data`: cannot read the array data", "checksum"],
        ),
        (
            "short member",
            with("data", short),
            vec!["`data`: the data end after 7 of 8 elements"],
        ),
        (
            "float indices",
            with("indices", npy(&[8], EX_INDICES.map(f64::from))),
            vec!["`indices` has dtype float64", "expected an integer dtype"],
        ),
        (
            "float32 data",
            with("data", npy(&[8], EX_DATA.map(|x| x as f32))),
            vec!["`data` has dtype float32", "expected float64"],
        ),
        (
            "integer rewards",
            with("rewards", npy(&[6], [0i64, 1, 0, 0, 1, 0])),
            vec!["`rewards` has dtype int64", "expected float64"],
        ),
        (
            "rewards length",
            with("rewards", f64s(&EX_REWARDS[..5])),
            vec!["`rewards` has length 5, expected 6"],
        ),
        (
            "data length",
            with("data", f64s(&EX_DATA[..7])),
            vec!["`data` has length 7, expected 8"],
        ),
        (
            "claimed states",
            with("n_states", scalar_i64(4)),
            vec!["`indptr` has length 7, expected 9"],
        ),
        (
            "claimed states, huge",
            with("n_states", scalar_i64(1 << 50)),
            vec!["`indptr` has length 7, expected 2251799813685249"],
        ),
        (
            "overflowing sizes",
            with("n_actions", npy(&[], [(1u64 << 63) | 1])),
            vec!["`n_states` × `n_actions` = 3 × 9223372036854775809 overflows"],
        ),
        (
            "negative n_states",
            with("n_states", scalar_i64(-3)),
            vec!["`n_states` is -3, which is negative"],
        ),
        (
            "NaN probability",
            data_with(6, f64::NAN),
            vec!["row 5 (state 2, action 1)", "NaN"],
        ),
        (
            "probability above 1",
            data_with(0, 1.5),
            vec!["row 0 (state 0, action 0)", "1.5"],
        ),
        (
            "negative probability",
            data_with(0, -0.5),
            vec!["row 0 (state 0, action 0)", "-0.5"],
        ),
        (
            "row sum",
            data_with(0, 0.4),
            vec!["row 0 (state 0, action 0): probabilities sum to 0.9"],
        ),
        (
            "index 99",
            with("indices", npy(&[8], big)),
            vec!["row 5 (state 2, action 1): next state 99 is out of range 0..3"],
        ),
        (
            "negative int64 index",
            with("indices", npy(&[8], neg)),
            vec!["`indices`[6] is -1", "(row 5: state 2, action 1)"],
        ),
        (
            "discount 1",
            with("discount", scalar_f64(1.0)),
            vec!["discount 1 is not in [0, 1)"],
        ),
        (
            "discount not scalar",
            with("discount", f64s(&[0.9])),
            vec!["`discount` must be a scalar", "(1,)"],
        ),
        (
            "2-D data",
            with("data", npy(&[2, 4], EX_DATA)),
            vec!["`data` must be 1-D", "(2, 4)"],
        ),
        (
            "missing data",
            without("data"),
            vec!["missing array `data`"],
        ),
        (
            "missing discount",
            without("discount"),
            vec!["`discount` is required"],
        ),
        (
            "missing actions",
            without("n_actions"),
            vec!["missing array `n_actions` (or `actions_per_state`)"],
        ),
        (
            "missing rewards",
            without("rewards"),
            vec!["missing array `rewards` (or `state_rewards`)"],
        ),
        (
            "unknown array",
            with("gamma", scalar_f64(0.9)),
            vec!["unknown array `gamma`"],
        ),
        (
            "both reward forms",
            with("state_rewards", f64s(&[0.0, 1.0, 2.0])),
            vec!["not both"],
        ),
        (
            "wrong format tag",
            with("format", npy(&[], [1i64])),
            vec!["`format` has dtype int64", "expected a string dtype"],
        ),
    ];
    for (what, bytes, needles) in cases {
        let p = write(&dir, "bad.npz", &bytes);
        let o = run([OsStr::new("solve"), p.as_os_str()]);
        let mut all = vec!["bad.npz: "];
        all.extend(needles.iter().copied());
        eprintln!("case: {what}");
        assert_one_line_error(&o, &all);
    }
}

/// A `format` array with the wrong tag is rejected, and a corrupted deflated member (flipped
/// byte in the compressed stream) is an error, not a panic.
#[test]
fn npz_format_tag_and_deflate_corruption() {
    let dir = scratch("npz-tag");
    // A 0-d `<U16` string array, as numpy stores `np.array("apprentice.mdp/2")`.
    let mut tag = Vec::new();
    {
        let ty: npyz::TypeStr = "<U16".parse().unwrap();
        let mut w = npyz::WriteOptions::<str>::new()
            .dtype(npyz::DType::Plain(ty))
            .shape(&[])
            .writer(&mut tag)
            .begin_nd()
            .unwrap();
        w.push("apprentice.mdp/2").unwrap();
        w.finish().unwrap();
    }
    let mut m = example_members();
    set(&mut m, "format", tag);
    let p = write(&dir, "tag.npz", stored(&m));
    assert_one_line_error(
        &run([OsStr::new("solve"), p.as_os_str()]),
        &["`format` is \"apprentice.mdp/2\""],
    );

    let mut deflated = zip_bytes(&example_members(), CompressionMethod::Deflated);
    // Flip bits in the middle of the first member's compressed data (after its 30-byte
    // local header and 10-byte name "indptr.npy").
    for b in &mut deflated[45..60] {
        *b ^= 0x5a;
    }
    let p = write(&dir, "flipped.npz", &deflated);
    let o = run([OsStr::new("solve"), p.as_os_str()]);
    assert_one_line_error(&o, &["flipped.npz: ", "`indptr`"]);
}

// ---------------------------------------------------------------------------------------------
// Command line

/// `--tolerance` must be positive and finite: 0, negative, NaN, infinite and underflowing
/// values exit 1 with one line; a non-number is a usage error (exit 2).
#[test]
fn tolerance_must_be_positive_finite() {
    let dir = scratch("tolerance");
    let w = World::json(&dir, "ex.json", EXAMPLE);
    for t in ["0", "-1", "NaN", "inf", "1e-400"] {
        run_err(
            &["solve", &w.mdp, "--method", "vi", "--tolerance", t],
            &["--tolerance must be a positive finite number"],
        );
    }
    let o = run(["solve", &w.mdp, "--tolerance", "abc"]);
    assert_eq!(o.status.code(), Some(2));
    run_ok(&["solve", &w.mdp, "--tolerance", "1e-6"]);
}

/// `--method soft` at α = 0.01 on [`TWO_STATE`]: the soft optimum satisfies
/// `V* ≤ V_α ≤ V* + α ln 2/(1−γ)` (log-sum-exp lies between max and max + α ln A, and the
/// soft operator is a γ-contraction), so with V* = (9, 10) every value lies in
/// `[V* − bound, V* + α ln 2/(1−γ) + bound]`; the document carries the temperature and a
/// stochastic policy whose most probable action in state 0 is the hard optimum 1.
#[test]
fn soft_solution_brackets_the_hard_optimum() {
    let dir = scratch("soft");
    let w = World::json(&dir, "two.json", TWO_STATE);
    let s = run_json(&["solve", &w.mdp, "--method", "soft", "--temperature", "0.01"]);
    let v = floats(&s["values"]);
    let b = s["bound"].as_f64().unwrap();
    let slack = 0.01 * 2f64.ln() / (1.0 - 0.9);
    for (x, star) in v.iter().zip([9.0, 10.0]) {
        assert!(
            *x >= star - b - 1e-12 && *x <= star + slack + b + 1e-12,
            "{v:?}"
        );
    }
    assert_eq!(s["temperature"].as_f64(), Some(0.01));
    assert_eq!(s["policy"][0], 1);
    let p0 = floats(&s["policy_probs"][0]);
    assert!((p0.iter().sum::<f64>() - 1.0).abs() < 1e-12 && p0[1] > p0[0]);
}

/// `--certify` proves [`TWO_STATE`]'s policy optimal in rational arithmetic: the certificate
/// is "exact" and the values are the exact V* = (9, 10) (exactly representable).
#[test]
fn certify_gives_the_exact_values() {
    let dir = scratch("certify");
    let w = World::json(&dir, "two.json", TWO_STATE);
    for method in ["vi", "pi"] {
        let s = run_json(&["solve", &w.mdp, "--method", method, "--certify"]);
        assert_eq!(s["certificate"], "exact");
        assert_eq!(floats(&s["values"]), vec![9.0, 10.0]);
    }
}

/// Options that cannot apply fail with one clear line before any work: `--certify` with the
/// soft method, a non-positive temperature, and the exact certificate on a model whose
/// probabilities (17-digit decimals from the Garnet generator) do not sum to exactly 1.
#[test]
fn inapplicable_options_fail_cleanly() {
    let dir = scratch("inapplicable");
    let w = World::json(&dir, "ex.json", EXAMPLE);
    for (args, needle) in [
        (vec!["--method", "soft", "--certify"], "does not apply"),
        (
            vec!["--method", "soft", "--temperature", "0"],
            "--temperature",
        ),
        (
            vec!["--method", "soft", "--temperature", "-1"],
            "--temperature",
        ),
    ] {
        let mut all = vec!["solve", &w.mdp];
        all.extend(args);
        run_err(&all, &[needle]);
    }
    let g = World::env_as(
        &dir,
        "g",
        &[
            "garnet",
            "--states",
            "5",
            "--actions",
            "2",
            "--branching",
            "3",
            "--discount",
            "0.9",
            "--seed",
            "1",
        ],
    );
    run_err(&["solve", &g.mdp, "--certify"], &["not exactly 1"]);
}

/// Wrong usage exits with status 2 (clap's report); `--help` exits 0.
#[test]
fn usage_errors_exit_2() {
    for args in [
        vec![],
        vec!["frobnicate"],
        vec!["solve"],
        vec!["solve", "m.json", "--method", "newton"],
        vec!["env", "garnet", "--states", "3"],
        vec!["env", "gridworld", "--out", "x.json"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    assert_ok(&run(["--help"]));
}

/// Files that cannot be read or written, and unknown extensions, fail with one line; a failed
/// run leaves no output file and no temporary file, and an existing output is untouched.
#[test]
fn file_problems_fail_with_one_line_and_leave_no_output() {
    let dir = scratch("files");
    let missing = dir.join("missing.json");
    assert_one_line_error(
        &run([OsStr::new("solve"), missing.as_os_str()]),
        &["cannot read", "missing.json", "No such file"],
    );
    let txt = write(&dir, "model.txt", EXAMPLE);
    assert_one_line_error(
        &run([OsStr::new("solve"), txt.as_os_str()]),
        &["use a .json or .npz extension"],
    );

    let bad = write(
        &dir,
        "bad.json",
        EXAMPLE.replace("[[0, 1.0]]", "[[0, 0.9]]"),
    );
    let out = dir.join("out.json");
    assert_one_line_error(
        &run([
            OsStr::new("solve"),
            bad.as_os_str(),
            OsStr::new("--out"),
            out.as_os_str(),
        ]),
        &["bad.json"],
    );
    assert!(!out.exists());
    std::fs::write(&out, "previous").unwrap();
    assert_one_line_error(
        &run([
            OsStr::new("solve"),
            bad.as_os_str(),
            OsStr::new("--out"),
            out.as_os_str(),
        ]),
        &["bad.json"],
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous");

    let good = write(&dir, "good.json", EXAMPLE);
    let nowhere = dir.join("no/such/dir/sol.json");
    assert_one_line_error(
        &run([
            OsStr::new("solve"),
            good.as_os_str(),
            OsStr::new("--out"),
            nowhere.as_os_str(),
        ]),
        &["cannot create a file in"],
    );
    let o = run([
        OsStr::new("env"),
        OsStr::new("garnet"),
        OsStr::new("--states"),
        OsStr::new("5"),
        OsStr::new("--actions"),
        OsStr::new("2"),
        OsStr::new("--branching"),
        OsStr::new("2"),
        OsStr::new("--out"),
        dir.join("g.csv").as_os_str(),
    ]);
    assert_one_line_error(&o, &["g.csv", "use a .json or .npz extension"]);

    let npz_out = dir.join("sol.npz");
    assert_one_line_error(
        &run([
            OsStr::new("solve"),
            good.as_os_str(),
            OsStr::new("--out"),
            npz_out.as_os_str(),
        ]),
        &["sol.npz", "use a .json extension"],
    );

    // A successful run replaces the file and leaves nothing else behind (`--quiet` anywhere).
    assert_ok(&run([
        OsStr::new("--quiet"),
        OsStr::new("solve"),
        good.as_os_str(),
        OsStr::new("-q"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]));
    assert_ok(&run([
        OsStr::new("solve"),
        good.as_os_str(),
        OsStr::new("--out"),
        out.as_os_str(),
    ]));
    assert!(io::read_solution(&out).is_ok());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["bad.json", "good.json", "model.txt", "out.json"]);
}

/// Garnet parameters outside the generator's domain fail with one line naming the setting.
#[test]
fn garnet_rejects_bad_parameters() {
    let base = ["env", "garnet", "--out", "-"];
    let cases: &[(&[&str], &str)] = &[
        (
            &["--states", "5", "--actions", "2", "--branching", "0"],
            "branching",
        ),
        (
            &["--states", "5", "--actions", "2", "--branching", "6"],
            "branching",
        ),
        (
            &["--states", "0", "--actions", "2", "--branching", "1"],
            "states",
        ),
        (
            &[
                "--states",
                "5",
                "--actions",
                "2",
                "--branching",
                "3",
                "--local",
                "0",
            ],
            "window",
        ),
        (
            &[
                "--states",
                "4000000000",
                "--actions",
                "4",
                "--branching",
                "5",
            ],
            "u32 index range",
        ),
        (
            &[
                "--states",
                "5",
                "--actions",
                "2",
                "--branching",
                "2",
                "--discount",
                "1",
            ],
            "discount 1 is not in [0, 1)",
        ),
        (
            &[
                "--states",
                "5",
                "--actions",
                "2",
                "--branching",
                "2",
                "--horizon",
                "0",
            ],
            "horizon must be a positive integer",
        ),
    ];
    for (args, needle) in cases {
        let o = run(base.iter().chain(args.iter()));
        assert_one_line_error(&o, &[needle]);
    }
    // γ = 1 is fine with a horizon.
    let o = run(base.iter().chain(
        [
            "--states",
            "5",
            "--actions",
            "2",
            "--branching",
            "2",
            "--discount",
            "1",
            "--horizon",
            "3",
        ]
        .iter(),
    ));
    assert_ok(&o);
    let m = mdp_json::from_slice(&o.stdout).unwrap();
    assert_eq!((m.mdp.discount(), m.mdp.horizon()), (1.0, Some(3)));
}

/// `-` reads the model from standard input and writes results to standard output.
#[test]
fn stdin_and_stdout() {
    let o = run_stdin(&["solve", "-", "--method", "pi"], TWO_STATE.as_bytes());
    assert_ok(&o);
    let s: SolutionFile = apprentice::io::solution::from_slice(&o.stdout).unwrap();
    assert_eq!(s.policy, Some(vec![1, 0]));
    let o = run_stdin(&["solve", "-"], b"{\"format\": \"apprentice.mdp/1\"");
    assert_one_line_error(&o, &["<stdin>: truncated"]);
}

/// The last-resort panic hook turns a panic into one `error:` line and exit status 1, without
/// Rust's "panicked at" text or a backtrace.
#[test]
fn panic_hook_prints_one_line() {
    let o = Command::new(BIN)
        .args(["solve", "x.json"])
        .env("APPRENTICE_TEST_PANIC", "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    assert_one_line_error(&o, &["internal error", "this is a bug"]);
}

/// Every world of `apprentice env` generates a model that reads back and solves; on RiskyPath
/// (docs/environments.md §7: safe path 0→1→2, state 2 pays 1, state 3 pays −100, horizon 5, rewards
/// on the state a step starts in) the default method is backward induction and the values are,
/// by hand, V_0 = (0+0+1+1+1, 0+1+1+1+1, 5·1, 5·(−100)) = (3, 4, 5, −500).
#[test]
fn env_worlds_generate_and_solve() {
    let dir = scratch("worlds");
    for world in [
        vec!["macro-gridworld", "--size", "8"],
        vec!["levine-gridworld", "--size", "8"],
        vec!["objectworld", "--size", "8"],
        vec!["slippery-gridworld", "--size", "4"],
        vec!["navigation", "--size", "3"],
        vec!["risky-path"],
        vec!["early-term", "--negative"],
        vec!["init-shift", "--learner"],
        vec!["branching"],
        vec!["cliff-world"],
    ] {
        let w = World::env(&dir, &world);
        let o = run_ok(&["solve", &w.mdp]);
        if world[0] == "risky-path" {
            let s = json(&o);
            assert_eq!(s["method"], "backward");
            assert_eq!(floats(&s["values"]), vec![3.0, 4.0, 5.0, -500.0]);
            // Evaluating the stored non-stationary policy by DP gives the same values, and
            // J = V_0(0) = 3 (all initial mass on state 0).
            let sol = write(&dir, "risky-sol.json", &o.stdout);
            let e = run_json(&["evaluate", &w.mdp, "--policy", sol.to_str().unwrap()]);
            assert_eq!(floats(&e["values"]), vec![3.0, 4.0, 5.0, -500.0]);
            assert_eq!(e["objective"].as_f64(), Some(3.0));
            assert_eq!(e["solver"], "dp");
        }
    }
    // Bad world parameters are one-line errors naming the parameter.
    let out = dir.join("bad.json");
    run_err(
        &[
            "env",
            "macro-gridworld",
            "--size",
            "15",
            "--out",
            out.to_str().unwrap(),
        ],
        &["block", "15"],
    );
}

/// `apprentice irl` runs every method on a small macro-cell world from demonstrations and from
/// the expert policy, writing a reward document whose `state_rewards` has one finite entry per
/// state and whose learned policy has one distribution per state; with the expert policy the
/// max-margin mixture's normalised performance is reported. Inconsistent inputs — a
/// demonstration visiting state 999 of a 64-state model, an empty demonstrations file, a model
/// without features for a feature-matching method, ε ≤ 0 — exit 1 with one line naming the
/// problem.
#[test]
fn irl_methods_write_rewards_and_reject_bad_inputs() {
    let dir = scratch("irl");
    // The expert is the stationary discounted optimum (the world declares a horizon, which
    // `solve` would otherwise solve by backward induction).
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "8"])
        .solved(&["--problem", "discounted"])
        .sampled(16, 20, 5);
    for method in ["projection", "max-margin", "mwal", "ng-russell"] {
        for (flag, file) in [("--demos", &w.demos), ("--policy", &w.sol)] {
            let r = run_json(&[
                "irl",
                method,
                "--mdp",
                &w.mdp,
                flag,
                file,
                "--iterations",
                "20",
            ]);
            assert_eq!(r["format"], "apprentice.reward/1");
            let rewards = floats(&r["state_rewards"]);
            assert_eq!(rewards.len(), 64, "{method} {flag}");
            assert!(rewards.iter().all(|x| x.is_finite()));
            assert_eq!(r["policy_probs"].as_array().unwrap().len(), 64);
            if method == "max-margin" && flag == "--policy" {
                let np = r["normalised_performance"].as_f64().unwrap();
                assert!(np.is_finite());
            }
        }
    }
    let bad = write(
        &dir,
        "bad.demos",
        "{\"states\": [0, 999], \"actions\": [1]}\n",
    );
    let bad = bad.to_str().unwrap();
    run_err(&["irl", "mwal", "--mdp", &w.mdp, "--demos", bad], &["999"]);
    let empty = write(&dir, "empty.demos", "");
    let o = run([
        "irl",
        "mwal",
        "--mdp",
        &w.mdp,
        "--demos",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let plain = World::json(&dir, "plain.json", TWO_STATE).solved(&[]);
    run_err(
        &[
            "irl",
            "projection",
            "--mdp",
            &plain.mdp,
            "--policy",
            &plain.sol,
        ],
        &["features"],
    );
    run_err(
        &[
            "irl",
            "projection",
            "--mdp",
            &w.mdp,
            "--policy",
            &w.sol,
            "--epsilon",
            "0",
        ],
        &["--epsilon"],
    );
}

/// `apprentice imitate` on IL2 UniformCliff (T = 5, written by `apprentice env`): the expert
/// (backward induction) always takes action 0 in state 0 at cost 0 and never visits state 1,
/// so exact BC copies it in state 0 and is uniform in state 1: J(π̂) = J(π*) = 0 (and, the
/// policy being stochastic, no deterministic `policy` list is written). DAgger's
/// first iterate is uniform (cost ½ per step, J = 2.5) and every later one is the expert, so
/// the uniform mixture of N = 10 iterates costs 2.5/10 = 0.25. Forward Training writes one
/// table per step. Bad horizons, β, and experts are one-line errors.
#[test]
fn imitate_learns_uniform_cliff_and_rejects_bad_input() {
    let dir = scratch("imitate");
    let w = World::env_as(
        &dir,
        "il2",
        &["uniform-cliff", "--horizon", "5", "--epsilon", "0.1"],
    );
    let m = w.mdp.as_str();
    let bc = w.file("bc.json");
    let o = run_ok(&["imitate", "bc", "--mdp", m, "--out", &bc]);
    assert!(
        stderr(&o).contains("J(pi_hat) = 0, J(pi*) = 0"),
        "{}",
        stderr(&o)
    );
    let doc = read_json(&bc);
    assert_eq!(
        doc["policy_probs"],
        serde_json::json!([[1.0, 0.0], [0.5, 0.5]])
    );
    // State 1 is uniform: no deterministic `policy` list may stand for this policy.
    assert!(doc.get("policy").is_none(), "{doc}");

    let o = run_ok(&["--quiet", "imitate", "dagger", "--mdp", m, "--out", "-"]);
    assert!(stderr(&o).is_empty());
    let o = run([
        "imitate",
        "dagger",
        "--mdp",
        m,
        "--iterations",
        "10",
        "--out",
        "-",
    ]);
    assert!(stderr(&o).contains("mixture_cost = 0.25"), "{}", stderr(&o));

    let o = run_ok(&["imitate", "forward", "--mdp", m, "--out", "-"]);
    let steps = json(&o)["policy_probs"].as_array().unwrap().len();
    assert_eq!(steps, 5);
    // The forward policy, read back as a non-stationary expert, reproduces J = 0.
    let fw = write(&dir, "fw.json", &o.stdout);
    let fw = fw.to_str().unwrap();
    let o = run_ok(&["imitate", "bc", "--mdp", m, "--expert", fw, "--out", "-"]);
    assert!(stderr(&o).contains("J(pi*) = 0,"), "{}", stderr(&o));

    run_err(
        &["imitate", "bc", "--mdp", m, "--horizon", "0", "--out", "-"],
        &["--horizon"],
    );
    run_err(
        &[
            "imitate", "dagger", "--mdp", m, "--beta", "1.5", "--out", "-",
        ],
        &["--beta", "[0, 1]"],
    );
    run_err(
        &[
            "imitate", "searn", "--mdp", m, "--beta", "-0.1", "--out", "-",
        ],
        &["--beta"],
    );
    let three = write(
        &dir,
        "three.json",
        r#"{"format": "apprentice.solution/1", "policy": [0, 0, 0]}"#,
    );
    run_err(
        &[
            "imitate",
            "bc",
            "--mdp",
            m,
            "--expert",
            three.to_str().unwrap(),
            "--out",
            "-",
        ],
        &["three.json"],
    );
    let bad = write(
        &dir,
        "bad.json",
        r#"{"format": "apprentice.solution/1", "policy_probs": [[0.7, 0.7], [1.0, 0.0]]}"#,
    );
    run_err(
        &[
            "imitate",
            "dagger",
            "--mdp",
            m,
            "--expert",
            bad.to_str().unwrap(),
            "--out",
            "-",
        ],
        &["bad.json"],
    );
    let steps4 = write(
        &dir,
        "steps4.json",
        r#"{"format": "apprentice.solution/1", "policy_probs": [[[1,0],[1,0]],[[1,0],[1,0]],[[1,0],[1,0]],[[1,0],[1,0]]]}"#,
    );
    run_err(
        &[
            "imitate",
            "bc",
            "--mdp",
            m,
            "--expert",
            steps4.to_str().unwrap(),
            "--out",
            "-",
        ],
        &["steps4.json", "horizon"],
    );
}

/// `--learner hedge|ogd` plugs a `src/online` learner (one per observation) into DAgger and
/// AggreVaTe. On IL2 UniformCliff (T = 5) the expert's action 0 at state 0 costs 0 in every
/// round while action 1 accumulates positive loss, so exponential weights (and the gradient
/// step) put more than half the mass on action 0 there; every written row is a distribution.
/// An unknown learner is a usage error (exit 2).
#[test]
fn imitate_with_online_learners() {
    let dir = scratch("imitate-online");
    let w = World::env_as(
        &dir,
        "il2",
        &["uniform-cliff", "--horizon", "5", "--epsilon", "0.1"],
    );
    let m = w.mdp.as_str();
    for method in ["dagger", "aggrevate"] {
        for learner in ["hedge", "ogd", "ftl"] {
            let doc = run_json(&[
                "--quiet",
                "imitate",
                method,
                "--mdp",
                m,
                "--learner",
                learner,
                "--out",
                "-",
            ]);
            let rows = doc["policy_probs"].as_array().unwrap();
            for r in rows {
                let p = floats(r);
                assert!(
                    (p.iter().sum::<f64>() - 1.0).abs() < 1e-9,
                    "{method}/{learner}: {p:?}"
                );
            }
            let p0 = floats(&rows[0]);
            assert!(p0[0] > 0.5, "{method}/{learner}: {p0:?}");
        }
    }
    let o = run(["imitate", "dagger", "--mdp", m, "--learner", "newton"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `apprentice irl maxent|mce` on a 6×6 slippery gridworld with horizon 18 (written by `env`),
/// from 32 demonstrations of the optimal expert: with `--l2 0.01` the regularised objective has
/// a unique maximiser, so L-BFGS stops on the gradient norm (termination
/// "gradient-tolerance", norm ≤ 1e-6), and the document holds one finite reward per state (or
/// per row with `--reward state-action`, per feature with `--reward features`), the policy and a
/// finite EVD ≥ 0 (up to rounding). Horizon 0, non-finite or negative settings, a policy instead
/// of demonstrations and a demonstration visiting state 999 exit 1 with one line naming the
/// problem.
#[test]
fn irl_entropy_methods_fit_and_reject_bad_inputs() {
    let dir = scratch("irl-entropy");
    let w = World::env_as(
        &dir,
        "slip",
        &["slippery-gridworld", "--size", "6", "--horizon", "18"],
    )
    .solved(&[])
    .sampled(32, 18, 9);
    let (m, s, d) = (w.mdp.as_str(), w.sol.as_str(), w.demos.as_str());
    for method in ["mce", "maxent"] {
        for (reward, field, len) in [
            ("state", "state_rewards", 36),
            ("state-action", "rewards", 144),
            ("features", "weights", 36),
        ] {
            let r = run_json(&[
                "irl",
                method,
                "--mdp",
                m,
                "--demos",
                d,
                "--l2",
                "0.01",
                "--reward",
                reward,
                "--iterations",
                "1000",
            ]);
            assert_eq!(r["format"], "apprentice.reward/1");
            assert_eq!(r["method"], method);
            let x = floats(&r[field]);
            assert_eq!(x.len(), len, "{method} {reward}");
            assert!(x.iter().all(|v| v.is_finite()));
            assert_eq!(r["termination"], "gradient-tolerance", "{method} {reward}");
            assert!(diag(&r, "gradient_norm").as_f64().unwrap() <= 1e-6);
            assert!(r["iterations"].as_u64().unwrap() >= 1);
            assert!(diag(&r, "objective").as_f64().unwrap().is_finite());
            let evd = r["evd"].as_f64().unwrap();
            assert!(evd.is_finite() && evd >= -1e-9, "{evd}");
            assert_eq!(r["policy_probs"].as_array().unwrap().len(), 36);
        }
    }
    // --l2-folds: λ chosen by cross-validation; the choice is the arg-max of the reported
    // held-out log-likelihoods, and refitting with --l2 set to it gives the same rewards.
    let r = run_json(&["irl", "mce", "--mdp", m, "--demos", d, "--l2-folds", "4"]);
    let sel = diag(&r, "l2_selection");
    let candidates = floats(&sel["candidates"]);
    assert_eq!(candidates, vec![1e-4, 1e-3, 1e-2, 1e-1, 1.0]);
    let held: Vec<f64> = sel["held_out_log_likelihood"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap_or(f64::NEG_INFINITY))
        .collect();
    let best = (0..held.len())
        .max_by(|&a, &b| held[a].total_cmp(&held[b]).then(b.cmp(&a)))
        .unwrap();
    let chosen = sel["chosen"].as_f64().unwrap();
    assert_eq!(chosen, candidates[best]);
    let lambda = chosen.to_string();
    let refit = run_json(&["irl", "mce", "--mdp", m, "--demos", d, "--l2", &lambda]);
    for (a, b) in floats(&r["state_rewards"])
        .iter()
        .zip(floats(&refit["state_rewards"]))
    {
        assert!((a - b).abs() < 1e-12);
    }
    for (extra, needle) in [
        (vec!["--l2-folds", "1"], "--l2-folds"),
        (vec!["--l2-folds", "4", "--l2", "0.1"], "--l2-folds"),
        (vec!["--l2-folds", "100"], "folds"),
    ] {
        let mut args = vec!["irl", "mce", "--mdp", m, "--demos", d];
        args.extend(extra);
        run_err(&args, &[needle]);
    }
    run_err(
        &["irl", "maxent", "--mdp", m, "--demos", d, "--l2-folds", "4"],
        &["--l2-folds"],
    );
    let bad = write(
        &dir,
        "bad.demos",
        "{\"states\": [0, 999], \"actions\": [1]}\n",
    );
    let b = bad.to_str().unwrap();
    for method in ["mce", "maxent"] {
        for (extra, needle) in [
            (["--horizon", "0"], "--horizon"),
            (["--tolerance", "nan"], "--tolerance"),
            (["--tolerance", "inf"], "--tolerance"),
            (["--l2", "-1"], "--l2"),
            (["--iterations", "0"], "--max-iterations"),
        ] {
            let mut args = vec!["irl", method, "--mdp", m, "--demos", d];
            args.extend(extra);
            run_err(&args, &[needle]);
        }
        run_err(&["irl", method, "--mdp", m, "--demos", b], &["999"]);
        run_err(&["irl", method, "--mdp", m, "--policy", s], &["--demos"]);
    }
}

/// `irl mlirl` and `irl birl` write `apprentice.reward/1` with their diagnostics (gradient
/// norm and iterations; acceptance rate, boundary rejections and PI runs) and the EVD against
/// the model's true reward; bad settings (K = 0, δ ≤ 0, zero samples, non-finite β, a policy
/// instead of demonstrations) exit with status 1 and one message naming the flag.
#[test]
fn irl_mlirl_and_birl_write_rewards_and_reject_bad_settings() {
    let dir = scratch("irl-bayes");
    // The expert is the stationary discounted optimum (the world declares a horizon, which
    // `solve` would otherwise solve by backward induction).
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&["--problem", "discounted"])
        .sampled(10, 8, 3);
    let with = |method: &str, extra: &[&str]| -> Output {
        let mut a = vec!["irl", method, "--mdp", &w.mdp, "--demos", &w.demos];
        a.extend(extra);
        run(a)
    };
    let o = with(
        "birl",
        &[
            "--samples",
            "2000",
            "--burn-in",
            "100",
            "--step",
            "0.25",
            "--seed",
            "1",
        ],
    );
    assert_ok(&o);
    let r = json(&o);
    assert_eq!(r["format"], "apprentice.reward/1");
    assert_eq!(r["method"], "birl");
    let mean = floats(&r["state_rewards"]);
    assert_eq!(mean.len(), 16);
    assert!(mean.iter().all(|x| x.abs() <= 1.0 + 1e-12));
    let acc = diag(&r, "acceptance_rate").as_f64().unwrap();
    assert!(acc > 0.0 && acc < 1.0);
    assert!(diag(&r, "boundary_rejections").as_u64().is_some());
    assert!(diag(&r, "policy_iterations").as_u64().is_some());
    assert!(r["evd"].as_f64().unwrap() >= -1e-9);
    for k in ["1", "2"] {
        let o = with(
            "mlirl",
            &[
                "--horizon",
                "8",
                "--intentions",
                k,
                "--restarts",
                "2",
                "--iterations",
                "5",
            ],
        );
        assert_ok(&o);
        let r = json(&o);
        assert_eq!(r["method"], "mlirl");
        assert_eq!(floats(&r["rewards"]).len(), 64);
        assert!(diag(&r, "gradient_norm").as_f64().unwrap().is_finite());
        assert!(r["iterations"].as_u64().is_some());
        assert!(r["evd"].as_f64().unwrap() >= -1e-9);
    }
    for (method, extra, needle) in [
        ("mlirl", vec!["--intentions", "0"], "--intentions"),
        ("birl", vec!["--step", "0"], "--step"),
        ("birl", vec!["--step", "-0.5"], "--step"),
        ("birl", vec!["--samples", "0"], "--samples"),
        ("birl", vec!["--beta", "nan"], "--beta"),
        ("mlirl", vec!["--beta", "inf"], "--beta"),
        ("mlirl", vec!["--horizon", "0"], "--horizon"),
    ] {
        assert_one_line_error(&with(method, &extra), &[needle]);
    }
    run_err(
        &["irl", "birl", "--mdp", &w.mdp, "--policy", &w.sol],
        &["--demos"],
    );
}

/// The macro gridworld of `irl_mlirl_and_birl_write_rewards_and_reject_bad_settings` (4×4, 10
/// expert demonstrations of 8 steps), written into `dir`: (model, demonstrations).
fn bayes_fixture(dir: &Path) -> (PathBuf, PathBuf) {
    let w = World::env_as(dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&[])
        .sampled(10, 8, 3);
    (PathBuf::from(w.mdp), PathBuf::from(w.demos))
}

/// Split-R̂ written out from its definition (BDA3 §11.4), independently of the library: halves
/// of every chain, W the mean within-half variance (divisor n − 1), B/n the variance of the
/// half means (divisor 2M − 1), R̂ = sqrt(((n − 1)/n·W + B/n)/W).
fn split_rhat_by_definition(chains: &[Vec<f64>]) -> f64 {
    let n = chains[0].len() / 2;
    let halves: Vec<&[f64]> = chains
        .iter()
        .flat_map(|c| [&c[..n], &c[c.len() - n..]])
        .collect();
    let means: Vec<f64> = halves
        .iter()
        .map(|h| h.iter().sum::<f64>() / n as f64)
        .collect();
    let w = halves
        .iter()
        .zip(&means)
        .map(|(h, m)| h.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n as f64 - 1.0))
        .sum::<f64>()
        / halves.len() as f64;
    let mm = means.iter().sum::<f64>() / means.len() as f64;
    let b = means.iter().map(|x| (x - mm).powi(2)).sum::<f64>() / (means.len() as f64 - 1.0);
    (((n as f64 - 1.0) / n as f64 * w + b) / w).sqrt()
}

/// `irl birl --chains 3 --chain-out`: the chain file (JSON Lines) has a header and one line per
/// draw; the written posterior mean is the mean of those draws (recomputed here from the file,
/// to 1e-12), and each state's `split_rhat` equals split-R̂ recomputed from the file by its
/// definition (to 1e-9 relative: two summation orders). A short chain (200 samples) is
/// flagged: a warning on stderr and in the file, `termination` "not-converged"; under
/// `--strict` the same run exits 1 with one line and writes neither file. `--chains 0` is a
/// one-line error.
#[test]
fn birl_reports_chain_diagnostics_and_warns_on_short_chains() {
    let dir = scratch("birl-diagnostics");
    let (mdp, demos) = bayes_fixture(&dir);
    let chain = dir.join("chain.jsonl");
    let out = dir.join("b.json");
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let args = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = [
            "irl",
            "birl",
            "--mdp",
            &s(&mdp),
            "--demos",
            &s(&demos),
            "--step",
            "0.25",
            "--seed",
            "1",
            "--burn-in",
            "50",
            "--samples",
            "200",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    let o = run(args(&[
        "--chains",
        "3",
        "--chain-out",
        &s(&chain),
        "--out",
        &s(&out),
    ]));
    assert_ok(&o);
    assert!(stderr(&o).contains("warning: birl:"), "{}", stderr(&o));
    let r = read_json(&out);
    assert_eq!(diag(&r, "chains"), 3);
    assert_eq!(r["termination"], "not-converged");
    assert!(!r["warnings"].as_array().unwrap().is_empty());
    let text = std::fs::read_to_string(&chain).unwrap();
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(header["format"], "apprentice.chain/1");
    assert_eq!(header["chains"], 3);
    assert_eq!(header["draws_per_chain"], 200);
    let mut chains = vec![vec![Vec::new(); 16]; 3];
    let mut count = 0;
    for line in lines {
        let d: serde_json::Value = serde_json::from_str(line).unwrap();
        let c = d["chain"].as_u64().unwrap() as usize;
        for (s, x) in floats(&d["reward"]).into_iter().enumerate() {
            chains[c][s].push(x);
        }
        count += 1;
    }
    assert_eq!(count, 600);
    let mean = floats(&r["state_rewards"]);
    let rhat = floats(diag(&r, "split_rhat"));
    for s in 0..16 {
        let all: f64 = chains.iter().map(|c| c[s].iter().sum::<f64>()).sum();
        assert!((mean[s] - all / 600.0).abs() < 1e-12, "state {s}");
        let per: Vec<Vec<f64>> = chains.iter().map(|c| c[s].clone()).collect();
        let expected = split_rhat_by_definition(&per);
        assert!(
            (rhat[s] - expected).abs() <= 1e-9 * expected,
            "state {s}: {} vs {expected}",
            rhat[s]
        );
    }
    assert_eq!(floats(diag(&r, "ess")).len(), 16);
    assert_eq!(floats(diag(&r, "mcse")).len(), 16);

    let strict_out = dir.join("strict.json");
    let strict_chain = dir.join("strict.jsonl");
    let mut a = vec!["--strict".to_string()];
    a.extend(args(&[
        "--chain-out",
        &s(&strict_chain),
        "--out",
        &s(&strict_out),
    ]));
    assert_one_line_error(&run(a), &["birl:", "[--strict]"]);
    assert!(!strict_out.exists() && !strict_chain.exists());
    assert_one_line_error(&run(args(&["--chains", "0"])), &["--chains"]);
}

/// `irl mlirl --l2 0.5`: the top-level `penalised_objective` is `log_likelihood − (λ/2)‖θ‖²`
/// with θ the written `weights` (checked to 1e-9), and the best restart (the one with the
/// largest penalised objective) carries the same two numbers. A one-iteration limit ends the
/// fit at its limit: a warning, `termination` "max-iterations"; EM with one iteration likewise
/// warns. Huge `--horizon` and `--restarts` are refused in one line naming the parameter and
/// the memory budget, and the budget follows `APPRENTICE_MEMORY_BUDGET` (a 1 KiB budget
/// refuses the default run; an unreadable value is an error).
#[test]
fn mlirl_names_objectives_apart_warns_at_limits_and_bounds_memory() {
    let dir = scratch("mlirl-trust");
    let (mdp, demos) = bayes_fixture(&dir);
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let base: Vec<String> = ["irl", "mlirl", "--mdp", &s(&mdp), "--demos", &s(&demos)]
        .iter()
        .map(|x| x.to_string())
        .collect();
    let with = |extra: &[&str]| {
        let mut a = base.clone();
        a.extend(extra.iter().map(|x| x.to_string()));
        run(a)
    };
    let o = with(&["--horizon", "8", "--l2", "0.5", "--restarts", "3"]);
    assert_ok(&o);
    let r = json(&o);
    let theta = floats(&r["weights"]);
    let ll = diag(&r, "log_likelihood").as_f64().unwrap();
    let pen = diag(&r, "penalised_objective").as_f64().unwrap();
    let norm2: f64 = theta.iter().map(|x| x * x).sum();
    assert!((pen - (ll - 0.25 * norm2)).abs() < 1e-9 * (1.0 + ll.abs()));
    let restarts = diag(&r, "restarts").as_array().unwrap();
    assert_eq!(restarts.len(), 3);
    let best = restarts
        .iter()
        .max_by(|a, b| {
            a["penalised_objective"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["penalised_objective"].as_f64().unwrap())
        })
        .unwrap();
    assert_eq!(best["penalised_objective"].as_f64().unwrap(), pen);
    assert_eq!(best["log_likelihood"].as_f64().unwrap(), ll);
    for x in restarts {
        assert!(
            x["log_likelihood"].as_f64().unwrap() >= x["penalised_objective"].as_f64().unwrap()
        );
    }

    // (`--iterations` is the name `irl` has on this branch; `--max-iterations` is its new name.)
    let o = with(&["--horizon", "8", "--iterations", "1", "--restarts", "1"]);
    assert_ok(&o);
    let r = json(&o);
    assert_eq!(r["termination"], "max-iterations");
    assert!(stderr(&o).contains("warning: mlirl:"), "{}", stderr(&o));
    assert_eq!(r["warnings"].as_array().unwrap().len(), 1);
    let o = with(&["--horizon", "8", "--intentions", "2", "--iterations", "1"]);
    assert_ok(&o);
    assert_eq!(json(&o)["termination"], "max-iterations");
    assert!(stderr(&o).contains("EM stopped"), "{}", stderr(&o));

    assert_one_line_error(
        &with(&["--horizon", "1000000000"]),
        &["horizon 1000000000", "APPRENTICE_MEMORY_BUDGET"],
    );
    assert_one_line_error(
        &with(&["--restarts", "1000000000"]),
        &["--restarts 1000000000", "memory budget"],
    );
    let budget = |value: &str| {
        Command::new(BIN)
            .args(&base)
            .args(["--horizon", "8"])
            .env("APPRENTICE_MEMORY_BUDGET", value)
            .stdin(Stdio::null())
            .output()
            .unwrap()
    };
    // 1K = 1024 bytes, printed in the shared compact form (one decimal of the largest binary unit).
    assert_one_line_error(&budget("1K"), &["1.0 KiB"]);
    assert_one_line_error(&budget("lots"), &["APPRENTICE_MEMORY_BUDGET", "lots"]);
    assert_ok(&budget("1G"));
}

/// Imitation on IL2 UniformCliff (T = 5; costs 0 for action 0 and 1 for action 1 in both
/// states, start in state 0, so the expert takes action 0 and stays in state 0):
/// - exact BC queries the expert at the one state of positive probability at each of the 5
///   steps: `labels` = 5; exact DAgger (10 rounds, every π_i stays in state 0: π_1 is the
///   expert by β_1 = 1, later iterates copy it) 10·5 = 50; both in the file under `imitation`;
/// - AggreVaTe with one sampled episode and one round: π̂_1 is the learner's initial uniform
///   policy, which pays ½ per step, so the mixture costs 5·½ = 2.5, and with β = 0 and an
///   optimal expert the bound is the identity J* + T(ε_regret + ε_class) = 2.5 (by the
///   performance difference lemma, on the exact losses) — also for 4 rounds on several seeds,
///   where bound = mixture_cost to 1e-12 and never below it;
/// - every method refuses `--horizon 10⁹` and `--max-iterations 10¹²` in one line naming them
///   (the old `--iterations` still works).
#[test]
fn imitate_metrics_labels_and_bounds_describe_the_run() {
    let dir = scratch("imitate-trust");
    let w = World::env_as(
        &dir,
        "il2",
        &["uniform-cliff", "--horizon", "5", "--epsilon", "0.1"],
    );
    let m = w.mdp.as_str();
    let imitation = |o: &Output| json(o)["imitation"].clone();
    let o = run(["imitate", "bc", "--mdp", m, "--out", "-"]);
    assert_ok(&o);
    let i = imitation(&o);
    assert_eq!(i["labels"], 5);
    assert_eq!(i["data"], "exact");
    assert_eq!(i["cost"], 0.0);
    assert_eq!(i["bound_on"], "cost");
    assert!(stderr(&o).contains("labels = 5"), "{}", stderr(&o));
    let o = run(["imitate", "dagger", "--mdp", m, "--out", "-"]);
    assert_ok(&o);
    let i = imitation(&o);
    assert_eq!(i["labels"], 50);
    assert_eq!(i["rounds"], 10);
    assert_eq!(i["termination"], "max-iterations");
    assert_eq!(i["bound_on"], "mixture_cost");
    assert!((i["mixture_cost"].as_f64().unwrap() - 0.25).abs() < 1e-12);

    let o = run([
        "imitate",
        "aggrevate",
        "--mdp",
        m,
        "--episodes",
        "1",
        "--max-iterations",
        "1",
        "--out",
        "-",
    ]);
    assert_ok(&o);
    let i = imitation(&o);
    assert!(
        (i["mixture_cost"].as_f64().unwrap() - 2.5).abs() < 1e-12,
        "{i}"
    );
    assert!((i["bound"].as_f64().unwrap() - 2.5).abs() < 1e-12, "{i}");
    for seed in ["0", "1", "2", "3"] {
        let o = run([
            "imitate",
            "aggrevate",
            "--mdp",
            m,
            "--episodes",
            "1",
            "--iterations",
            "4",
            "--seed",
            seed,
            "--out",
            "-",
        ]);
        assert_ok(&o);
        let i = imitation(&o);
        let (b, mix) = (
            i["bound"].as_f64().unwrap(),
            i["mixture_cost"].as_f64().unwrap(),
        );
        assert!((b - mix).abs() < 1e-12 && b >= 0.0, "seed {seed}: {i}");
    }

    for method in ["bc", "forward", "smile", "searn", "dagger", "aggrevate"] {
        assert_one_line_error(
            &run([
                "imitate",
                method,
                "--mdp",
                m,
                "--horizon",
                "1000000000",
                "--out",
                "-",
            ]),
            &["horizon 1000000000", "memory budget"],
        );
    }
    for method in ["smile", "searn", "dagger", "aggrevate"] {
        assert_one_line_error(
            &run([
                "imitate",
                method,
                "--mdp",
                m,
                "--max-iterations",
                "1000000000000",
                "--out",
                "-",
            ]),
            &["--max-iterations 1000000000000", "memory budget"],
        );
    }
}

// ---- issue 11 (apprenticeship IRL, demonstrations, sampling) ----

/// `T`-step feature expectations and return of a stationary policy `probs[s][a]`, by forward
/// dynamic programming written out here from the definitions (independent of the library's
/// occupancy code): `d_0 = ρ`, `d_{t+1}(s') = Σ_{s,a} d_t(s) π(a|s) P(s'|s,a)`,
/// `μ_T = Σ_{t<T} γ^t Σ_s d_t(s) φ(s)`, `J_T = Σ_{t<T} γ^t Σ_{s,a} d_t(s) π(a|s) r(s,a)`.
fn horizon_features_and_return(mdp: &apprentice::Mdp, probs: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let phi = mdp.features().expect("features");
    let (n, k) = (mdp.n_states(), phi.dim());
    let horizon = mdp.horizon().expect("a horizon");
    let g = mdp.discount();
    let mut d = mdp.initial().to_vec();
    let (mut mu, mut j, mut w) = (vec![0.0; k], 0.0, 1.0);
    for _ in 0..horizon {
        let mut next = vec![0.0; n];
        for s in 0..n {
            for (i, x) in phi.row(s).iter().enumerate() {
                mu[i] += w * d[s] * x;
            }
            for (a, pa) in probs[s].iter().enumerate() {
                let row = mdp.row(s, a);
                let mass = d[s] * pa;
                j += w * mass * mdp.rewards()[row];
                let (ns, ps) = mdp.successors(row);
                for (&t, &p) in ns.iter().zip(ps) {
                    next[t as usize] += mass * p;
                }
            }
        }
        d = next;
        w *= g;
    }
    (mu, j)
}

/// `J*_T = ρᵀV_0` by backward induction `V_T = 0`, `V_t(s) = max_a r(s,a) + γ Σ P V_{t+1}`.
fn horizon_optimal_return(mdp: &apprentice::Mdp) -> f64 {
    let n = mdp.n_states();
    let mut v = vec![0.0; n];
    for _ in 0..mdp.horizon().unwrap() {
        v = (0..n)
            .map(|s| {
                (0..mdp.n_actions(s))
                    .map(|a| {
                        let row = mdp.row(s, a);
                        let (ns, ps) = mdp.successors(row);
                        mdp.rewards()[row]
                            + mdp.discount()
                                * ns.iter()
                                    .zip(ps)
                                    .map(|(&t, p)| p * v[t as usize])
                                    .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
    }
    mdp.initial().iter().zip(&v).map(|(r, x)| r * x).sum()
}

fn table(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(floats).collect()
}

/// Issue 11 item 3: on the 8×8 macro-cell world with its horizon T = 20, `irl projection`,
/// `max-margin` and `mwal` write the per-episode mixture, and every number describes the
/// policy it is written beside. Recomputed here by forward DP from the file alone: the
/// mixture's `μ_T = Σλᵢ μ_T(πᵢ)` gives the reported `distance` (`‖μ_T − μ_E‖₂`, μ_E of the
/// solved expert by the same DP) or MWAL's `margin` (`min_i (μ_T − μ_E)_i`) to 1e-9, its
/// return `Σλᵢ J_T(πᵢ)` gives `evd = J*_T − J` (J*_T by backward induction) and
/// `evd_normalised = evd/(J*_T − J_T(uniform))`; the written stationarised `policy_probs`
/// gives the numbers under `"stationarised"`. Tolerance 1e-9: the DP and the library's
/// finite-horizon passes differ only by summation order over 20 steps of ~1e2-sized sums.
#[test]
fn irl_mixture_numbers_describe_the_written_mixture() {
    let dir = scratch("irl-mixture");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "8"])
        .solved(&["--problem", "discounted"]);
    let (m, s) = (w.mdp.as_str(), w.sol.as_str());
    let mdp = io::read_mdp(m).unwrap().mdp;
    assert_eq!(mdp.horizon(), Some(20));
    let expert = io::read_solution(s).unwrap().to_policy(&mdp).unwrap();
    let expert_probs: Vec<Vec<f64>> = (0..mdp.n_states())
        .map(|s| expert.action_probs(&mdp, s))
        .collect();
    let (mu_e, _) = horizon_features_and_return(&mdp, &expert_probs);
    let uniform: Vec<Vec<f64>> = (0..mdp.n_states())
        .map(|s| vec![1.0 / mdp.n_actions(s) as f64; mdp.n_actions(s)])
        .collect();
    let (_, j_uniform) = horizon_features_and_return(&mdp, &uniform);
    let j_star = horizon_optimal_return(&mdp);
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{what}: {a} vs {b}"
        );
    };
    for method in ["projection", "max-margin", "mwal"] {
        let r = run_json(&[
            "irl",
            method,
            "--mdp",
            m,
            "--policy",
            s,
            "--epsilon",
            "0.05",
            "-q",
        ]);
        let mixture = r["mixture"].as_array().expect("a mixture");
        let mut mu = vec![0.0; mu_e.len()];
        let (mut j, mut total) = (0.0, 0.0);
        for c in mixture {
            let w = c["weight"].as_f64().unwrap();
            let probs = table(&c["policy_probs"]);
            assert_eq!(probs.len(), 64);
            let (mu_i, j_i) = horizon_features_and_return(&mdp, &probs);
            for (o, x) in mu.iter_mut().zip(&mu_i) {
                *o += w * x;
            }
            j += w * j_i;
            total += w;
        }
        close(total, 1.0, "weights");
        let distance = |mu: &[f64]| {
            mu.iter()
                .zip(&mu_e)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        let margin = |mu: &[f64]| {
            mu.iter()
                .zip(&mu_e)
                .map(|(a, b)| a - b)
                .fold(f64::INFINITY, f64::min)
        };
        let stat = &r["stationarised"];
        let (mu_s, j_s) = horizon_features_and_return(&mdp, &table(&r["policy_probs"]));
        if method == "mwal" {
            close(
                diag(&r, "margin").as_f64().unwrap(),
                margin(&mu),
                "mwal margin",
            );
            close(
                stat["margin"].as_f64().unwrap(),
                margin(&mu_s),
                "stationarised margin",
            );
        } else {
            let d = diag(&r, "distance").as_f64().unwrap();
            close(d, distance(&mu), method);
            assert!(d <= 0.05, "{method} converged to ε: {d}");
            assert_eq!(r["termination"], "converged");
            close(stat["distance"].as_f64().unwrap(), distance(&mu_s), method);
        }
        close(r["evd"].as_f64().unwrap(), j_star - j, "evd");
        close(
            r["evd_normalised"].as_f64().unwrap(),
            (j_star - j) / (j_star - j_uniform),
            "evd_normalised",
        );
        close(
            stat["evd"].as_f64().unwrap(),
            j_star - j_s,
            "stationarised evd",
        );
    }
}

/// Issue 11 item 8: a model without rewards (the `rewards` field removed from the macro-cell
/// world) is accepted by `irl projection`, `mwal`, `birl`, `maxent` and `mce`, which then write `"evd": null`
/// with an `evd_note`; a model whose rewards are all 0 is treated the same (every policy has
/// the same value, so an EVD of 0 would read as perfect). With the original rewards the EVD is
/// a number.
#[test]
fn irl_without_a_true_reward_writes_no_evd() {
    let dir = scratch("irl-no-reward");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&[])
        .sampled_with(8, 10, &[]);
    let (m, d) = (w.mdp.as_str(), w.demos.as_str());
    let mut doc = read_json(m);
    let rows = doc["rewards"].as_array().unwrap().len();
    doc.as_object_mut().unwrap().remove("rewards");
    let bare = write(&dir, "bare.json", doc.to_string());
    doc["rewards"] = serde_json::json!(vec![0.0; rows]);
    let zero = write(&dir, "zero.json", doc.to_string());
    for model in [&bare, &zero] {
        for (method, extra) in [
            ("projection", vec![]),
            ("mwal", vec![]),
            ("birl", vec!["--samples", "200"]),
            ("maxent", vec!["--l2", "0.1", "--horizon", "10"]),
            ("mce", vec!["--l2", "0.1", "--horizon", "10"]),
        ] {
            let mut args = vec!["-q", "irl", method, "--mdp", model.to_str().unwrap()];
            args.extend(["--demos", d]);
            args.extend(extra);
            let r = run_json(&args);
            assert!(r["evd"].is_null(), "{method}: {}", r["evd"]);
            assert!(r["evd_normalised"].is_null());
            assert!(r["evd_note"].as_str().unwrap().contains("reward"));
            // The soft policy's EVD would be against the placeholder zeros: not written.
            assert!(r.get("evd_soft_policy").is_none(), "{method}");
            assert!(
                r["diagnostics"].get("evd_soft_policy").is_none(),
                "{method}"
            );
        }
    }
    let r = run_json(&["-q", "irl", "projection", "--mdp", m, "--demos", d]);
    assert!(r["evd"].as_f64().is_some());
}

/// Issue 11 item 8: a demonstration with a step of probability 0 under the model (the
/// macro-cell world moves at most one cell per step, so state 0 → state 15, the opposite
/// corner of the 4×4 grid, is impossible) is refused by every `irl` method with the trajectory, step and
/// states named; `--allow-impossible` accepts it for deliberately mismatched experiments.
#[test]
fn irl_rejects_impossible_demonstrations_unless_allowed() {
    let dir = scratch("irl-impossible");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"]);
    let m = w.mdp.as_str();
    let mdp = io::read_mdp(m).unwrap().mdp;
    let (ns, _) = mdp.successors(mdp.row(0, 0));
    assert!(!ns.contains(&15), "the step must be impossible: {ns:?}");
    let bad = write(
        &dir,
        "bad.demos",
        "{\"states\": [0, 0], \"actions\": [0]}\n{\"states\": [0, 15], \"actions\": [0]}\n",
    );
    let b = bad.to_str().unwrap();
    for method in [
        "projection",
        "max-margin",
        "mwal",
        "ng-russell",
        "birl",
        "maxent",
        "mce",
    ] {
        run_err(
            &["irl", method, "--mdp", m, "--demos", b],
            &[
                "trajectory 1, step 0",
                "state 0",
                "state 15",
                "probability 0",
            ],
        );
    }
    run_ok(&[
        "-q",
        "irl",
        "projection",
        "--mdp",
        m,
        "--demos",
        b,
        "--allow-impossible",
    ]);
    run_ok(&[
        "-q",
        "irl",
        "mce",
        "--mdp",
        m,
        "--demos",
        b,
        "--l2",
        "0.1",
        "--horizon",
        "2",
        "--allow-impossible",
    ]);
}

/// Issue 11 items 7 and 8: the iteration limit is `--max-iterations` (the old `--iterations`
/// still works); stopping there short of ε is a warning on stderr, recorded in the file with
/// `"termination": "max-iterations"`, and an error under `--strict` (no file written); a
/// request whose per-round storage exceeds the memory budget (10¹² rounds, or 2000 rounds under
/// a 1 MiB `APPRENTICE_MEMORY_BUDGET`) is refused at once naming `--max-iterations`.
#[test]
fn irl_iteration_limits_warn_refuse_and_record() {
    let dir = scratch("irl-limits");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "8"])
        .solved(&["--problem", "discounted"]);
    let (m, s) = (w.mdp.as_str(), w.sol.as_str());
    for flag in ["--max-iterations", "--iterations"] {
        let o = run_ok(&[
            "irl",
            "projection",
            "--mdp",
            m,
            "--policy",
            s,
            flag,
            "2",
            "--epsilon",
            "1e-6",
        ]);
        let e = stderr(&o);
        assert!(
            e.contains("warning: projection stopped at --max-iterations 2"),
            "{e}"
        );
        let r = json(&o);
        assert_eq!(r["termination"], "max-iterations");
        assert_eq!(diag(&r, "rounds"), 2);
        assert_eq!(r["warnings"].as_array().unwrap().len(), 1);
    }
    let out = dir.join("strict.json");
    assert_one_line_error(
        &run([
            "--strict",
            "irl",
            "max-margin",
            "--mdp",
            m,
            "--policy",
            s,
            "--max-iterations",
            "2",
            "--epsilon",
            "1e-6",
            "--out",
            out.to_str().unwrap(),
        ]),
        &["--max-iterations 2", "--strict"],
    );
    assert!(!out.exists());
    for method in ["projection", "max-margin", "mwal"] {
        assert_one_line_error(
            &run([
                "irl",
                method,
                "--mdp",
                m,
                "--policy",
                s,
                "--max-iterations",
                "1000000000000",
            ]),
            &[
                "--max-iterations 1000000000000",
                "budget",
                "APPRENTICE_MEMORY_BUDGET",
            ],
        );
    }
    let o = Command::new(BIN)
        .args(["irl", "mwal", "--mdp", m, "--policy", s])
        .args(["--max-iterations", "2000"])
        .env("APPRENTICE_MEMORY_BUDGET", "1M")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_one_line_error(&o, &["--max-iterations 2000", "1.0 MiB"]);
}

/// Issue 11 item 7: `sample` streams its output. 12 000 episodes of 1 000 steps hold 96 MB of
/// indices if collected (8 bytes per step), but run to completion under a 48 MiB address-space
/// limit (`ulimit -v`), writing one header plus 12 000 trajectory lines; a single episode
/// beyond the memory budget (`--length 10¹²`: 8 TB) is refused naming `--length`; and the first
/// episodes of a longer run are those of a shorter run with the same seed (the documented
/// stream layout).
#[test]
fn sample_streams_with_bounded_memory_and_refuses_huge_episodes() {
    let dir = scratch("sample-stream");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&["--problem", "discounted"]);
    let (m, s) = (w.mdp.as_str(), w.sol.as_str());
    let script = format!(
        "ulimit -v 49152 && exec '{BIN}' sample '{m}' --policy '{s}' --episodes 12000 --length 1000 --out - | wc -l"
    );
    let o = Command::new("sh").args(["-c", &script]).output().unwrap();
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "12001",
        "{}",
        stderr(&o)
    );
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    run_err(
        &[
            "sample",
            m,
            "--policy",
            s,
            "--episodes",
            "3",
            "--length",
            "1000000000000",
            "--out",
            "-",
        ],
        &["--length 1000000000000", "budget"],
    );
    let lines = |n: &str| -> Vec<String> {
        let o = run(
            ["sample", m, "--policy", s, "--episodes", n, "--length", "6"]
                .into_iter()
                .chain(["--seed", "9", "--out", "-"]),
        );
        assert_ok(&o);
        String::from_utf8(o.stdout)
            .unwrap()
            .lines()
            .skip(1)
            .map(String::from)
            .collect()
    };
    let (short, long) = (lines("3"), lines("7"));
    assert_eq!((short.len(), long.len()), (3, 7));
    assert_eq!(short[..], long[..3]);
}

// ---------------------------------------------------------------------------------------------
// Issue 11 (planning): finite-horizon semantics, iteration limits, memory budget.

/// TWO_STATE with a horizon: state 0 can stay (reward 0) or move to the absorbing state 1
/// (reward 1 per step), γ = 0.9.
fn two_state_with_horizon(t: usize) -> String {
    TWO_STATE.replace(
        "\"discount\": 0.9",
        &format!("\"discount\": 0.9, \"horizon\": {t}"),
    )
}

/// Issue 11 item 5: one rule for models with a horizon. On TWO_STATE with horizon 3 (by hand:
/// V_2 = (0, 1), V_1 = (0.9, 1.9), V_0 = (1.71, 2.71); at the last step both actions of state 0
/// give 0, so the lowest index 0 is chosen) `solve` runs backward induction by default and
/// records `"problem": "finite-horizon"`, `"horizon": 3`; a stationary method is refused with
/// one line naming `--problem discounted`; with that flag the discounted optimum (closed form
/// V* = (0.9/(1−0.9), 1/(1−0.9)) = (9, 10)) is written with `"problem": "discounted"`.
/// `evaluate` follows the same rule (T-step value by DP unless `--problem discounted`), and a
/// non-stationary policy on a model without a horizon is refused unless `--problem
/// finite-horizon` asks for its T-step value explicitly (then the same V_0).
#[test]
fn finite_horizon_models_follow_one_rule() {
    let dir = scratch("fh-rule");
    let m = write(&dir, "h.json", two_state_with_horizon(3));
    let plain = write(&dir, "plain.json", TWO_STATE);
    let (ms, ps) = (m.to_str().unwrap(), plain.to_str().unwrap());
    let o = run_ok(&["solve", ms]);
    let s = json(&o);
    assert_eq!(s["method"], "backward");
    assert_eq!(s["problem"], "finite-horizon");
    assert_eq!(s["horizon"], 3);
    let v = floats(&s["values"]);
    assert!(
        (v[0] - 1.71).abs() < 1e-12 && (v[1] - 2.71).abs() < 1e-12,
        "{v:?}"
    );
    assert_eq!(s["policy_probs"][0][0], serde_json::json!([0.0, 1.0]));
    assert_eq!(s["policy_probs"][2][0], serde_json::json!([1.0, 0.0]));
    let fh_sol = write(&dir, "fh-sol.json", &o.stdout);
    for method in ["vi", "gs", "pi", "mpi", "lp"] {
        run_err(
            &["solve", ms, "--method", method],
            &["h.json", "horizon 3", "--problem discounted"],
        );
    }
    let o = run_ok(&["solve", ms, "--problem", "discounted"]);
    let s = json(&o);
    assert_eq!(s["problem"], "discounted");
    assert_eq!(s["method"], "pi");
    let v = floats(&s["values"]);
    assert!(
        (v[0] - 9.0).abs() < 1e-12 && (v[1] - 10.0).abs() < 1e-12,
        "{v:?}"
    );
    let disc_sol = write(&dir, "disc-sol.json", &o.stdout);
    // --problem finite-horizon needs a horizon; backward induction needs the finite problem.
    run_err(
        &["solve", ps, "--problem", "finite-horizon"],
        &["--problem finite-horizon", "declares none"],
    );
    run_err(
        &[
            "solve",
            ms,
            "--problem",
            "discounted",
            "--method",
            "backward",
        ],
        &["--method backward", "--problem discounted"],
    );
    // evaluate: the stationary optimum of the discounted problem, over the horizon by default.
    let eval = |model: &Path, policy: &Path, extra: &[&str]| {
        let (model, policy) = (model.to_str().unwrap(), policy.to_str().unwrap());
        let mut args = vec!["evaluate", model, "--policy", policy];
        args.extend(extra);
        run(args)
    };
    let o = eval(&m, &disc_sol, &[]);
    assert_ok(&o);
    let e = json(&o);
    assert_eq!(
        (e["problem"].as_str(), e["solver"].as_str()),
        (Some("finite-horizon"), Some("dp"))
    );
    assert_eq!(e["horizon"], 3);
    let v = floats(&e["values"]);
    assert!(
        (v[0] - 1.71).abs() < 1e-12 && (v[1] - 2.71).abs() < 1e-12,
        "{v:?}"
    );
    let o = eval(&m, &disc_sol, &["--problem", "discounted"]);
    assert_ok(&o);
    let e = json(&o);
    assert_eq!(e["problem"], "discounted");
    assert!(e.get("horizon").is_none());
    let v = floats(&e["values"]);
    assert!(
        (v[0] - 9.0).abs() < 1e-12 && (v[1] - 10.0).abs() < 1e-12,
        "{v:?}"
    );
    // A discounted model: discounted evaluation, recorded as such.
    let o = eval(&plain, &disc_sol, &[]);
    assert_ok(&o);
    assert_eq!(json(&o)["problem"], "discounted");
    // Non-stationary policy (3 tables) on the model without a horizon: refused unless explicit.
    assert_one_line_error(
        &eval(&plain, &fh_sol, &[]),
        &["3 per-step tables", "--problem finite-horizon"],
    );
    assert_one_line_error(
        &eval(&plain, &fh_sol, &["--problem", "discounted"]),
        &["non-stationary", "stationary policy"],
    );
    let o = eval(&plain, &fh_sol, &["--problem", "finite-horizon"]);
    assert_ok(&o);
    let e = json(&o);
    assert_eq!(
        (e["problem"].as_str(), e["horizon"].as_u64()),
        (Some("finite-horizon"), Some(3))
    );
    let v = floats(&e["values"]);
    assert!(
        (v[0] - 1.71).abs() < 1e-12 && (v[1] - 2.71).abs() < 1e-12,
        "{v:?}"
    );
    // Older spellings of `termination` are still read.
    let old = write(
        &dir,
        "old.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0], "termination": "policy_stable"}"#,
    );
    assert_ok(&eval(&plain, &old, &[]));
}

/// Issue 11 item 7: a model with horizon 10⁹ (discount 1) is refused before allocating, by
/// `solve` and by `evaluate`, with one line naming the horizon and the memory budget (by hand:
/// ≥ 10⁹·2·8 bytes of values alone, above the default 4 GiB); a budget set through
/// `APPRENTICE_MEMORY_BUDGET` is obeyed (100 bytes refuse even horizon 3 on two states, whose
/// per-step tables alone take 3·4·8 = 96 bytes plus their per-state lists).
#[test]
fn huge_horizons_are_refused_with_the_budget_named() {
    let dir = scratch("fh-budget");
    let huge = write(
        &dir,
        "huge.json",
        TWO_STATE.replace(
            "\"discount\": 0.9",
            "\"discount\": 1.0, \"horizon\": 1000000000",
        ),
    );
    let policy = write(
        &dir,
        "p.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0]}"#,
    );
    let o = Command::new(BIN)
        .args([OsStr::new("solve"), huge.as_os_str()])
        .env_remove("APPRENTICE_MEMORY_BUDGET")
        .output()
        .unwrap();
    assert_one_line_error(
        &o,
        &[
            "huge.json",
            "horizon 1000000000",
            "memory budget of 4.0 GiB",
            "APPRENTICE_MEMORY_BUDGET",
        ],
    );
    let o = Command::new(BIN)
        .args([
            OsStr::new("evaluate"),
            huge.as_os_str(),
            OsStr::new("--policy"),
            policy.as_os_str(),
        ])
        .env_remove("APPRENTICE_MEMORY_BUDGET")
        .output()
        .unwrap();
    assert_one_line_error(&o, &["horizon 1000000000", "memory budget"]);
    let small = write(&dir, "small.json", two_state_with_horizon(3));
    let o = Command::new(BIN)
        .args([OsStr::new("solve"), small.as_os_str()])
        .env("APPRENTICE_MEMORY_BUDGET", "100")
        .output()
        .unwrap();
    assert_one_line_error(&o, &["horizon 3", "memory budget"]);
    let o = Command::new(BIN)
        .args([OsStr::new("solve"), small.as_os_str()])
        .env("APPRENTICE_MEMORY_BUDGET", "1M")
        .output()
        .unwrap();
    assert_ok(&o);
}

/// A 30-state reflecting random walk (±1 with probability 1/2, clamped), two identical actions,
/// reward 1 in the last state, γ = 0.999 — the issue's slow chain.
fn random_walk_json() -> String {
    let n = 30;
    let mut rows = Vec::new();
    for s in 0..n {
        let (l, r) = (s.max(1) - 1, (s + 1).min(n - 1));
        let row = format!("[[{l}, 0.5], [{r}, 0.5]]");
        rows.push(row.clone());
        rows.push(row);
    }
    let mut rewards = vec!["0"; n];
    rewards[n - 1] = "1";
    format!(
        r#"{{"format": "apprentice.mdp/1", "states": {n}, "actions": 2, "discount": 0.999, "transitions": [{}], "state_rewards": [{}]}}"#,
        rows.join(", "),
        rewards.join(", ")
    )
}

/// Issue 11 items 2 and 7 on the command line: `solve --method gs` on the slow random walk
/// certifies 1e-8 (it used to stop with a false stall at a bound of 30) and agrees with policy
/// iteration (a second method) within the two certified bounds; `--max-iterations` stops every
/// iterative method at its limit with `"termination": "max-iterations"`, a warning on stderr
/// and in the file, and the start line saying the limit; `--strict` turns the warning into exit
/// 1 with no file written.
#[test]
fn iteration_limits_and_gauss_seidel_on_a_slow_chain() {
    let dir = scratch("limits");
    let m = write(&dir, "walk.json", random_walk_json());
    // The start line is printed where progress is shown: with `--progress` off a terminal.
    let o = run([
        OsStr::new("--progress"),
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("--method"),
        OsStr::new("gs"),
    ]);
    assert_ok(&o);
    let gs = json(&o);
    assert_eq!(gs["termination"], "converged");
    assert!(gs["bound"].as_f64().unwrap() <= 1e-8);
    assert!(
        stderr(&o).starts_with(
            "solve: gs, discounted problem (discount 0.999), tolerance 1e-8, no iteration limit"
        ),
        "{}",
        stderr(&o)
    );
    let o = run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("--method"),
        OsStr::new("pi"),
    ]);
    assert_ok(&o);
    let pi = json(&o);
    let (a, b) = (floats(&gs["values"]), floats(&pi["values"]));
    let allowed = gs["bound"].as_f64().unwrap() + pi["bound"].as_f64().unwrap();
    for s in 0..30 {
        assert!(
            (a[s] - b[s]).abs() <= allowed,
            "state {s}: {} vs {}",
            a[s],
            b[s]
        );
    }
    for method in ["vi", "gs", "mpi", "soft"] {
        let out = dir.join(format!("{method}.json"));
        let o = run([
            OsStr::new("--progress"),
            OsStr::new("solve"),
            m.as_os_str(),
            OsStr::new("--method"),
            OsStr::new(method),
            OsStr::new("--max-iterations"),
            OsStr::new("10"),
            OsStr::new("--out"),
            out.as_os_str(),
        ]);
        assert_ok(&o);
        let e = stderr(&o);
        assert!(
            e.contains("at most 10 iterations")
                && e.contains("warning: ")
                && e.contains("iteration limit"),
            "{method}: {e}"
        );
        let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
        assert_eq!(s["termination"], "max-iterations", "{method}");
        assert_eq!(s["iterations"], 10, "{method}");
        assert_eq!(s["warnings"].as_array().unwrap().len(), 1, "{method}");
        let strict = dir.join(format!("{method}-strict.json"));
        let o = run([
            OsStr::new("--strict"),
            OsStr::new("solve"),
            m.as_os_str(),
            OsStr::new("--method"),
            OsStr::new(method),
            OsStr::new("--max-iterations"),
            OsStr::new("10"),
            OsStr::new("--out"),
            strict.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{method}");
        assert!(stderr(&o).contains("[--strict]"), "{method}");
        assert!(!strict.exists(), "{method}");
    }
    // Policy iteration on TWO_STATE: the myopic start (action 0 at state 0) needs one
    // improvement step; a limit of 1 stops right there, after evaluating the improved policy.
    let two = write(&dir, "two.json", TWO_STATE);
    let o = run([
        OsStr::new("--quiet"),
        OsStr::new("solve"),
        two.as_os_str(),
        OsStr::new("--method"),
        OsStr::new("pi"),
        OsStr::new("--max-iterations"),
        OsStr::new("1"),
    ]);
    assert_ok(&o);
    assert!(stderr(&o).is_empty());
    let s = json(&o);
    assert_eq!(s["termination"], "max-iterations");
    assert_eq!(s["policy"], serde_json::json!([1, 0]));
    // A limit on a direct method is refused rather than ignored.
    assert_one_line_error(
        &run([
            OsStr::new("solve"),
            two.as_os_str(),
            OsStr::new("--method"),
            OsStr::new("lp"),
            OsStr::new("--max-iterations"),
            OsStr::new("5"),
        ]),
        &["--max-iterations does not apply", "lp"],
    );
    // Zero is not a limit.
    let o = run([
        OsStr::new("solve"),
        two.as_os_str(),
        OsStr::new("--max-iterations"),
        OsStr::new("0"),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// Issue 11 item 1, the reported reproduction: discounted MCE on the 2×2 slippery world at
/// γ = 0.9 with `--l2 0.01` used to refuse to start ("soft value iteration: the bound stalled
/// at 2.35e-12 above the tolerance 1e-12"); it now fits to the gradient tolerance. Expected:
/// `termination = gradient-tolerance` and `‖∇‖ ≤ 1e-6` (the default tolerance), finite
/// rewards, no warnings; the optimum's first-order condition is checked independently by the
/// library test `discounted_mce_runs_at_high_discounts_and_meets_the_first_order_condition`.
#[test]
fn mce_discounted_reproduction_of_issue_11_item_1_runs() {
    let dir = scratch("mce-issue11-item1");
    let w = World::env_as(
        &dir,
        "w",
        &["slippery-gridworld", "--size", "2", "--discount", "0.9"],
    )
    .solved(&[])
    .sampled(20, 20, 1);
    let r = run_json(&[
        "irl", "mce", "--mdp", &w.mdp, "--demos", &w.demos, "--l2", "0.01",
    ]);
    assert_eq!(r["termination"], "gradient-tolerance");
    assert!(diag(&r, "gradient_norm").as_f64().unwrap() <= 1e-6);
    assert_eq!(diag(&r, "l2").as_f64(), Some(0.01));
    assert!(floats(&r["state_rewards"]).iter().all(|x| x.is_finite()));
    assert_eq!(r["warnings"].as_array().map(Vec::len), Some(0));
    // EVD normalised by J* − J^unif: both ≥ 0 and zero together (the value itself is checked
    // by the library test `normalised_evd_matches_the_hand_computation`).
    let evd = r["evd"].as_f64().unwrap();
    let n = r["evd_normalised"].as_f64().unwrap();
    assert!(
        evd >= -1e-9 && n >= -1e-9 && (evd == 0.0) == (n == 0.0),
        "{evd} {n}"
    );
    // Length-20 episodes at γ = 0.9 carry the counts' mass Σ_{t≤20} 0.9^t (21 recorded states
    // per episode, state rewards), so the feasibility gap is at least the missing tail
    // 10 − mass of an infinite occupancy.
    let mass = diag(&r, "counts_mass").as_f64().unwrap();
    let gap = diag(&r, "feasibility_gap").as_f64().unwrap();
    assert!(gap >= 10.0 - mass - 1e-6, "gap {gap}, mass {mass}");
}

/// Issue 11 item 6: without `--l2` or `--l2-folds`, `irl mce` on demonstrations chooses λ by
/// 5-fold cross-validation (recorded with `"default": true`), and the file records `l2`,
/// `termination`, `warnings`, `evd_normalised` and `feasibility_gap`; `--l2 0` still fits the
/// unregularised dual. An iteration limit of 1 stops the fit early: a warning on stderr and in
/// the file, and under `--strict` exit 1 with that warning as the one error line and no file.
#[test]
fn mce_default_lambda_is_cross_validated_and_limits_warn() {
    let dir = scratch("mce-issue11-item6");
    let w = World::env_as(
        &dir,
        "w",
        &["slippery-gridworld", "--size", "3", "--horizon", "8"],
    )
    .solved(&[])
    .sampled(10, 8, 2);
    let (m, d) = (w.mdp.as_str(), w.demos.as_str());
    let r = run_json(&["irl", "mce", "--mdp", m, "--demos", d]);
    let sel = diag(&r, "l2_selection");
    assert_eq!(sel["default"], true);
    assert_eq!(sel["folds"], 5);
    assert_eq!(diag(&r, "l2"), &sel["chosen"]);
    for key in ["termination", "warnings", "evd_normalised"] {
        assert!(r.get(key).is_some(), "{key} missing");
    }
    assert!(r["diagnostics"].get("feasibility_gap").is_some());
    let explicit = run_json(&["irl", "mce", "--mdp", m, "--demos", d, "--l2", "0"]);
    assert!(explicit["diagnostics"].get("l2_selection").is_none());
    assert!(explicit.get("l2_selection").is_none());
    assert_eq!(diag(&explicit, "l2").as_f64(), Some(0.0));
    // The iteration limit.
    let limited = run([
        "irl",
        "mce",
        "--mdp",
        m,
        "--demos",
        d,
        "--l2",
        "0.01",
        "--iterations",
        "1",
    ]);
    assert_ok(&limited);
    assert!(
        stderr(&limited).contains("iteration limit"),
        "{}",
        stderr(&limited)
    );
    let r = json(&limited);
    assert_eq!(r["termination"], "max-iterations");
    assert!(r["warnings"][0]
        .as_str()
        .unwrap()
        .contains("iteration limit"));
    let out = w.file("strict.json");
    run_err(
        &[
            "--strict",
            "irl",
            "mce",
            "--mdp",
            m,
            "--demos",
            d,
            "--l2",
            "0.01",
            "--iterations",
            "1",
            "--out",
            &out,
        ],
        &["iteration limit"],
    );
    assert!(!Path::new(&out).exists());
}

/// Issue 11 item 7: `--horizon 10⁹` in `irl maxent|mce` is refused before allocating, with
/// one line naming the horizon, the estimate and the budget (10⁹ × 16 rows × 8 bytes ≈ 119 GiB
/// for MCE, more for MaxEnt, against the default 4 GiB).
#[test]
fn entropy_irl_refuses_horizons_over_the_memory_budget() {
    let dir = scratch("mce-issue11-item7");
    let w = World::env_as(&dir, "w", &["slippery-gridworld", "--size", "2"])
        .solved(&[])
        .sampled_with(2, 4, &[]);
    for method in ["mce", "maxent"] {
        run_err(
            &[
                "irl",
                method,
                "--mdp",
                &w.mdp,
                "--demos",
                &w.demos,
                "--l2",
                "0.1",
                "--horizon",
                "1000000000",
            ],
            &[
                "horizon 1000000000",
                "memory budget",
                "APPRENTICE_MEMORY_BUDGET",
            ],
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Hostile input, output targets and interrupted writes (issue 11, items 7–9: readers)

/// Runs the binary under an address-space limit of `limit_kb` KiB (`ulimit -v`), so that an
/// allocation of what a header merely declares would abort instead of succeeding lazily.
fn run_capped(limit_kb: u64, args: &[&OsStr]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {limit_kb} && exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("sh runs")
}

/// An .npy member with a hand-written header (version 1.0, padded like numpy's) and raw data.
fn raw_npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(data);
    out
}

/// Sets the uncompressed size of member `name` in the central directory of a zip archive to
/// `size` (a lie; the local header keeps the true size, which the reader ignores).
fn lie_about_size(zip: &mut [u8], name: &str, size: u32) {
    let mut i = 0;
    while i + 46 <= zip.len() {
        if zip[i..i + 4] == [b'P', b'K', 1, 2] {
            let n = u16::from_le_bytes([zip[i + 28], zip[i + 29]]) as usize;
            if &zip[i + 46..i + 46 + n] == name.as_bytes() {
                zip[i + 24..i + 28].copy_from_slice(&size.to_le_bytes());
                return;
            }
        }
        i += 1;
    }
    panic!("no central directory entry {name}");
}

/// Renames every occurrence of the member name `from` (local headers and central directory)
/// to `to` of the same length: the zip writer refuses duplicate names, so a duplicate is made
/// by renaming.
fn rename_member(zip: &mut [u8], from: &str, to: &str) {
    assert_eq!(from.len(), to.len());
    let (f, t) = (from.as_bytes(), to.as_bytes());
    let mut i = 0;
    while i + f.len() <= zip.len() {
        if &zip[i..i + f.len()] == f {
            zip[i..i + f.len()].copy_from_slice(t);
        }
        i += 1;
    }
}

/// Sizes declared by a file are checked against the model and the memory budget before the
/// data are inflated or allocated. Each archive is a few KB; each run is capped at 2 GiB of
/// address space, far below what the headers declare (6 GB of `data`, 4 GB of uint8 `indices`,
/// a 4 GB `.npy` header, 11 GiB of state names, 28 TiB of transitions), so any allocation of a
/// declared size would abort: every case must end in one clean line. Expected lengths are
/// those of the docs/formats.md example (8 entries, 6 rows); sizes by hand: 3 × 10⁹ UTF-32
/// characters × 4 bytes = 1.2·10¹⁰ B = 11.2 GiB; 2⁴⁰ entries × 28 B = 28 TiB.
#[test]
fn hostile_npz_declared_sizes_are_refused_before_allocating() {
    let dir = scratch("hostile-npz");
    let with = |name: &str, bytes: Vec<u8>| {
        let mut m = example_members();
        set(&mut m, name, bytes);
        zip_bytes(&m, CompressionMethod::Deflated)
    };
    let data_bytes: Vec<u8> = EX_DATA.iter().flat_map(|x| x.to_le_bytes()).collect();
    // A v2 header whose 4-byte length says 4 GB.
    let mut v2 = b"\x93NUMPY\x02\x00".to_vec();
    v2.extend_from_slice(&u32::MAX.to_le_bytes());
    v2.extend_from_slice(b"{'descr': '<f8'");
    // 64 MB of zeros after a correct 8-entry header, while the central directory says the
    // member holds 200 bytes: reading stops one byte after the 8 entries.
    let mut bomb_data = raw_npy("<f8", "(8,)", &data_bytes);
    bomb_data.resize(bomb_data.len() + (64 << 20), 0);
    let mut bomb = with("data", bomb_data);
    lie_about_size(&mut bomb, "data.npy", 200);
    let huge_ptr = npy(&[7], [0i64, 2, 3, 4, 5, 6, 1 << 40]);
    // The end-of-central-directory record claims 65000 members (the zip reader would reserve
    // room for all of them before reading the first).
    let mut many = stored(&example_members());
    let eocd = many.len() - 22;
    assert_eq!(many[eocd..eocd + 4], [b'P', b'K', 5, 6]);
    many[eocd + 8..eocd + 12].copy_from_slice(&[0xe8, 0xfd, 0xe8, 0xfd]);
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "data declares 750000000 entries",
            with("data", raw_npy("<f8", "(750000000,)", &data_bytes)),
            vec!["`data` has length 750000000, expected 8"],
        ),
        (
            "uint8 indices declare 4e9 entries",
            with("indices", raw_npy("|u1", "(4000000000,)", &[1, 2, 0, 1, 2, 2, 0, 2])),
            vec!["`indices` has length 4000000000, expected 8"],
        ),
        (
            "v2 header of 4 GB",
            with("rewards", v2),
            vec![
                "`rewards`: not a readable .npy array",
                "the header declares 4294967295 bytes, more than the limit of 65536",
            ],
        ),
        (
            "state names of 11 GiB",
            with("state_names", raw_npy("<U1000000000", "(3,)", b"abcd")),
            vec![
                "the string array `state_names` (3 entries of 4000000000 bytes) needs about 11.2 GiB",
                "APPRENTICE_MEMORY_BUDGET",
            ],
        ),
        (
            "deflate bomb with a lying size",
            bomb,
            vec!["`data`: the member holds more data than its shape (8,) says"],
        ),
        (
            "65000 members declared",
            many,
            vec!["the archive declares 65000 members; an MDP archive has at most 64"],
        ),
        (
            "indptr claims 2^40 entries",
            with("indptr", huge_ptr),
            vec!["the transitions (1099511627776 entries", "needs about 28.0 TiB"],
        ),
    ];
    for (what, bytes, needles) in cases {
        assert!(bytes.len() < 1 << 20, "{what}: the archive is small");
        let p = write(&dir, "bad.npz", &bytes);
        let o = run_capped(2 << 20, &[OsStr::new("solve"), p.as_os_str()]);
        eprintln!("case: {what}");
        let mut all = vec!["bad.npz: "];
        all.extend(needles);
        assert_one_line_error(&o, &all);
    }
    // The budget itself: a valid model over a budget of 1 KiB is refused naming the budget;
    // an unparsable budget is an error, not the default.
    let p = write(&dir, "ok.npz", stored(&example_members()));
    let o = Command::new(BIN)
        .args([OsStr::new("solve"), p.as_os_str()])
        .env("APPRENTICE_MEMORY_BUDGET", "100")
        .output()
        .unwrap();
    assert_one_line_error(&o, &["more than the memory budget of 100 bytes"]);
    let o = Command::new(BIN)
        .args([OsStr::new("solve"), p.as_os_str()])
        .env("APPRENTICE_MEMORY_BUDGET", "lots")
        .output()
        .unwrap();
    assert_one_line_error(&o, &["APPRENTICE_MEMORY_BUDGET", "cannot read \"lots\""]);
}

/// Ambiguous archives are refused naming the member or key: two members `rewards.npy` (the
/// second would have won), and `.npy` headers with a duplicate or an unknown key.
#[test]
fn hostile_npz_duplicate_members_and_header_keys() {
    let dir = scratch("hostile-dup");
    let mut m = example_members();
    m.push(("rewardz".into(), f64s(&[1000.0; 6])));
    let mut dup = stored(&m);
    rename_member(&mut dup, "rewardz.npy", "rewards.npy");
    let p = write(&dir, "dup.npz", &dup);
    assert_one_line_error(
        &run([OsStr::new("solve"), p.as_os_str()]),
        &["dup.npz: ", "two members named `rewards.npy`"],
    );
    let header_cases = [
        (
            "{'descr': '<f8', 'fortran_order': False, 'shape': (), 'shape': (6,)}",
            "the key `shape` appears twice",
        ),
        (
            "{'descr': '<f8', 'fortran_order': False, 'shape': (), 'units': 'm'}",
            "unknown key `units`",
        ),
    ];
    for (header, needle) in header_cases {
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
        bytes.extend_from_slice(header.as_bytes());
        bytes.extend_from_slice(&0.9f64.to_le_bytes());
        let mut m = example_members();
        set(&mut m, "discount", bytes);
        let p = write(&dir, "key.npz", stored(&m));
        assert_one_line_error(
            &run([OsStr::new("solve"), p.as_os_str()]),
            &["key.npz: ", "`discount`: not a readable .npy array", needle],
        );
    }
}

/// Demonstrations: a duplicate key is refused naming it, and a 65 MiB line (above the
/// documented 64 MiB limit) is refused naming the line, under a 2 GiB address-space cap.
#[test]
fn hostile_demos_duplicate_key_and_long_line() {
    let dir = scratch("hostile-demos");
    let m = write(&dir, "m.json", TWO_STATE);
    let d = write(
        &dir,
        "dup.demos",
        "{\"states\": [0, 1], \"actions\": [1], \"actions\": [0]}\n",
    );
    let o = run([
        OsStr::new("irl"),
        OsStr::new("projection"),
        OsStr::new("--mdp"),
        m.as_os_str(),
        OsStr::new("--demos"),
        d.as_os_str(),
    ]);
    assert_one_line_error(&o, &["line 1: duplicate key `actions`"]);
    let mut long = b"{\"states\": [0], \"actions\": [1]}\n{\"states\": [".to_vec();
    while long.len() < 65 << 20 {
        long.extend_from_slice(b"0, ");
    }
    long.extend_from_slice(b"0], \"actions\": []}\n");
    let d = write(&dir, "long.demos", &long);
    let o = run_capped(
        2 << 20,
        &[
            OsStr::new("irl"),
            OsStr::new("projection"),
            OsStr::new("--mdp"),
            m.as_os_str(),
            OsStr::new("--demos"),
            d.as_os_str(),
        ],
    );
    assert_one_line_error(&o, &["line 2: the line is longer than 64 MiB"]);
}

/// A model with per-transition rewards r(s, a, s'): the rewards are the expectations
/// computed by hand, r(0,0) = 0.5·2 + 0.5·4 = 3, r(0,1) = 10, r(1,0) = 1,
/// r(1,1) = 0.25·(−4) + 0.75·8 = 5 (row 3 is given out of order; the stored order is by next
/// state). JSON → .npz → JSON keeps the transition rewards exactly, and `solve` gives the
/// values of the same model written with those r(s, a) (to 1e-9, the solver's tolerance
/// scale). A next state listed twice in a row is refused.
#[test]
fn transition_rewards_round_trip_json_and_npz() {
    let dir = scratch("transition-rewards");
    let text = r#"{"format": "apprentice.mdp/1", "states": 2, "actions": 2, "discount": 0.9,
      "transitions": [[[0, 0.5], [1, 0.5]], [[1, 1]], [[1, 1]], [[1, 0.75], [0, 0.25]]],
      "transition_rewards": [[2, 4], [10], [1], [8, -4]]}"#;
    let p = write(&dir, "tr.json", text);
    let f = io::read_mdp(&p).unwrap();
    assert_eq!(f.mdp.rewards(), &[3.0, 10.0, 1.0, 5.0]);
    assert_eq!(
        f.transition_rewards.as_deref(),
        Some(&[2.0, 4.0, 10.0, 1.0, -4.0, 8.0][..])
    );
    let npz = dir.join("tr.npz");
    io::write_mdp(&npz, &f).unwrap();
    let g = io::read_mdp(&npz).unwrap();
    assert_eq!(g.transition_rewards, f.transition_rewards);
    assert_eq!(g.mdp.rewards(), f.mdp.rewards());
    let back = dir.join("back.json");
    io::write_mdp(&back, &g).unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&back).unwrap()).unwrap();
    assert_eq!(
        doc["transition_rewards"],
        serde_json::json!([[2.0, 4.0], [10.0], [1.0], [-4.0, 8.0]])
    );
    assert!(doc.get("rewards").is_none());
    assert_eq!(
        io::read_mdp(&back).unwrap().transition_rewards,
        f.transition_rewards
    );

    let plain = write(
        &dir,
        "plain.json",
        r#"{"format": "apprentice.mdp/1", "states": 2, "actions": 2, "discount": 0.9,
      "transitions": [[[0, 0.5], [1, 0.5]], [[1, 1]], [[1, 1]], [[0, 0.25], [1, 0.75]]],
      "rewards": [3, 10, 1, 5]}"#,
    );
    let a = run([OsStr::new("solve"), npz.as_os_str()]);
    let b = run([OsStr::new("solve"), plain.as_os_str()]);
    assert_ok(&a);
    assert_ok(&b);
    for (x, y) in floats(&json(&a)["values"])
        .iter()
        .zip(floats(&json(&b)["values"]))
    {
        assert!((x - y).abs() <= 1e-9, "{x} vs {y}");
    }

    let dup = text.replace("[[1, 0.75], [0, 0.25]]", "[[1, 0.75], [1, 0.25]]");
    let p = write(&dir, "dup.json", dup);
    assert_one_line_error(
        &run([OsStr::new("solve"), p.as_os_str()]),
        &["row 3 (state 1, action 1) lists next state 1 twice"],
    );
    let short = text.replace("[8, -4]", "[8]");
    let p = write(&dir, "short.json", short);
    assert_one_line_error(
        &run([OsStr::new("solve"), p.as_os_str()]),
        &["`transition_rewards`[3] has 1 rewards, `transitions`[3] has 2 entries"],
    );
}

/// Writing to a closed standard output, or to a pipe whose reader has gone, is exit 1 with
/// one line (the output was lost); before, the first exited 0.
#[test]
fn output_to_closed_stdout_or_pipe_fails() {
    let dir = scratch("closed-stdout");
    let m = write(&dir, "m.json", TWO_STATE);
    let o = Command::new("sh")
        .arg("-c")
        .arg("exec \"$0\" solve \"$1\" --out - >&-")
        .arg(BIN)
        .arg(&m)
        .output()
        .unwrap();
    assert_one_line_error(&o, &["cannot write to standard output", "closed"]);
    // A model large enough that its solution (~1 MB) cannot fit in a pipe buffer.
    let big = dir.join("big.json");
    assert_ok(&run([
        OsStr::new("env"),
        OsStr::new("garnet"),
        OsStr::new("--states"),
        OsStr::new("40000"),
        OsStr::new("--actions"),
        OsStr::new("2"),
        OsStr::new("--branching"),
        OsStr::new("2"),
        OsStr::new("--out"),
        big.as_os_str(),
    ]));
    let mut child = Command::new(BIN)
        .args([
            OsStr::new("solve"),
            big.as_os_str(),
            OsStr::new("--out"),
            OsStr::new("-"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_one_line_error(&o, &["cannot write to standard output", "Broken pipe"]);
}

/// `--out` writes through what the path is: a character device made with mknod (the same
/// device as /dev/null) stays a device; a FIFO is written in place (a reader receives the
/// document); /dev/stdout is the standard output; a symlink stays a symlink and its target is
/// replaced. Before, each of these was replaced by a regular file.
#[cfg(unix)]
#[test]
fn output_through_device_fifo_stdout_and_symlink() {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    let dir = scratch("out-targets");
    let m = write(&dir, "m.json", TWO_STATE);
    let dev = dir.join("null");
    let made = Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "3"])
        .status()
        .unwrap();
    assert!(made.success(), "mknod needs root");
    assert_ok(&run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("-o"),
        dev.as_os_str(),
    ]));
    let meta = std::fs::symlink_metadata(&dev).unwrap();
    assert!(meta.file_type().is_char_device());
    // Linux encodes device (1, 3) as (1 << 8) | 3.
    assert_eq!(meta.rdev(), (1 << 8) | 3);

    let fifo = dir.join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    assert_ok(&run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("-o"),
        fifo.as_os_str(),
    ]));
    let got: serde_json::Value = serde_json::from_slice(&reader.join().unwrap()).unwrap();
    assert_eq!(got["format"], "apprentice.solution/1");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());

    let o = run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("-o"),
        OsStr::new("/dev/stdout"),
    ]);
    assert_ok(&o);
    // V* = (9, 10) by the Bellman equation of TWO_STATE.
    let v = floats(&json(&o)["values"]);
    assert!(
        (v[0] - 9.0).abs() < 1e-6 && (v[1] - 10.0).abs() < 1e-6,
        "{v:?}"
    );

    let real = write(&dir, "real.json", "old");
    std::os::unix::fs::symlink("real.json", dir.join("link.json")).unwrap();
    let link = dir.join("link.json");
    assert_ok(&run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("-o"),
        link.as_os_str(),
    ]));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&real).unwrap()).unwrap();
    assert_eq!(doc["format"], "apprentice.solution/1");
}

/// A write interrupted by SIGTERM or SIGINT leaves neither the target nor a temporary; one
/// killed by SIGKILL leaves its temporary, which the next write to the same target removes
/// (its process is gone). The test hook APPRENTICE_TEST_WRITE_PAUSE_MS holds the write open
/// after the document is in the temporary and before the rename.
#[cfg(unix)]
#[test]
fn interrupted_write_leaves_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    let dir = scratch("interrupted");
    let m = write(&dir, "m.json", TWO_STATE);
    let out = dir.join("out.json");
    let temporaries = || -> Vec<String> {
        std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp"))
            .collect()
    };
    for (signal, number) in [("TERM", 15), ("INT", 2), ("KILL", 9)] {
        let mut child = Command::new(BIN)
            .args([
                OsStr::new("solve"),
                m.as_os_str(),
                OsStr::new("-o"),
                out.as_os_str(),
            ])
            .env("APPRENTICE_TEST_WRITE_PAUSE_MS", "20000")
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut waited = 0;
        while temporaries().is_empty() {
            assert!(waited < 20_000, "no temporary appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
            waited += 5;
        }
        let pid = child.id().to_string();
        assert!(Command::new("kill")
            .args([&format!("-{signal}"), pid.as_str()])
            .status()
            .unwrap()
            .success());
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(number), "{signal}");
        assert!(!out.exists(), "{signal}");
        if signal == "KILL" {
            assert_eq!(temporaries().len(), 1, "SIGKILL cannot be handled");
        } else {
            assert!(temporaries().is_empty(), "{signal}: {:?}", temporaries());
        }
    }
    assert_ok(&run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("-o"),
        out.as_os_str(),
    ]));
    assert!(out.exists());
    assert!(temporaries().is_empty(), "{:?}", temporaries());
}

/// Negative values of numeric options are values, not flags: each reaches the option's own
/// range check and exits 1 with one line (before, clap exited 2 reading `-inf` as a flag).
#[test]
fn negative_numeric_values_get_range_errors() {
    let dir = scratch("negative-values");
    let m = write(&dir, "m.json", TWO_STATE);
    let o = run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("--tolerance"),
        OsStr::new("-inf"),
    ]);
    assert_one_line_error(
        &o,
        &["--tolerance must be a positive finite number, got -inf"],
    );
    let o = run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("--tolerance"),
        OsStr::new("-0.1"),
    ]);
    assert_one_line_error(&o, &["got -0.1"]);
    let out = dir.join("w.json");
    let o = run([
        OsStr::new("env"),
        OsStr::new("macro-gridworld"),
        OsStr::new("--fail"),
        OsStr::new("-0.1"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    assert_one_line_error(&o, &["`fail`", "[0, 1]", "-0.1"]);
    // A missing value is still a usage error.
    let o = run([
        OsStr::new("solve"),
        m.as_os_str(),
        OsStr::new("--tolerance"),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// Numbers in error messages are compact: a row whose probabilities sum to the smallest
/// subnormal 5e-324 is reported as `5e-324` (the full decimal is 751 characters), so the
/// line stays short.
#[test]
fn subnormal_numbers_in_errors_are_compact() {
    let dir = scratch("subnormal");
    let text = TWO_STATE.replace(
        "[[0, 1]], [[1, 1]], [[1, 1]]",
        "[[0, 5e-324]], [[1, 1]], [[1, 1]]",
    );
    let p = write(&dir, "m.json", text);
    let o = run([OsStr::new("solve"), p.as_os_str()]);
    assert_one_line_error(
        &o,
        &["row 0 (state 0, action 0): probabilities sum to 5e-324, not 1"],
    );
    assert!(stderr(&o).len() < 200, "{}", stderr(&o));
}

/// A full device (/dev/full, through a symlink with the right extension) gives one clean
/// line naming the output, for JSON and .npz alike (before, the .npz case had the zip crate's
/// debug text glued to it).
#[cfg(unix)]
#[test]
fn full_disk_error_is_one_clean_line() {
    let dir = scratch("full-disk");
    let m = write(&dir, "m.json", TWO_STATE);
    for name in ["full.json", "full.npz"] {
        let link = dir.join(name);
        std::os::unix::fs::symlink("/dev/full", &link).unwrap();
        let args: Vec<&OsStr> = if name.ends_with("npz") {
            vec![
                OsStr::new("env"),
                OsStr::new("garnet"),
                OsStr::new("--states"),
                OsStr::new("5"),
                OsStr::new("--actions"),
                OsStr::new("2"),
                OsStr::new("--branching"),
                OsStr::new("2"),
                OsStr::new("--out"),
                link.as_os_str(),
            ]
        } else {
            vec![
                OsStr::new("solve"),
                m.as_os_str(),
                OsStr::new("--out"),
                link.as_os_str(),
            ]
        };
        let o = run(args);
        assert_one_line_error(
            &o,
            &[
                &format!("cannot write {}", link.display()),
                "No space left on device",
            ],
        );
        assert!(!stderr(&o).contains("ZipWriter"), "{}", stderr(&o));
    }
}

/// Issue 11 item 7: `irl birl --progress` off a terminal prints plain progress lines (the
/// first one as soon as the first chain has made `PROGRESS_STEPS` = 1024 steps, so a run of
/// 1 chain × (1000 + 2000) steps prints at least "birl: 1024 of 3000 PolicyWalk steps"), and
/// without `--progress` nothing but the result reaches stderr; `--max-iterations` (which birl
/// has no use for) is refused rather than silently ignored.
#[test]
fn birl_shows_progress_when_asked() {
    let dir = scratch("birl-progress");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&["--problem", "discounted"])
        .sampled_with(4, 8, &[]);
    let m = w.mdp.as_str();
    let demos = PathBuf::from(&w.demos);
    let base = [
        "irl",
        "birl",
        "--mdp",
        m,
        "--demos",
        demos.to_str().unwrap(),
        "--chains",
        "1",
        "--burn-in",
        "1000",
        "--samples",
        "2000",
    ];
    let o = run(["--progress"].iter().chain(base.iter()));
    assert_ok(&o);
    assert!(
        stderr(&o).contains("birl: 1024 of 3000 PolicyWalk steps"),
        "{}",
        stderr(&o)
    );
    let o = run(["-q"].iter().chain(base.iter()));
    assert_ok(&o);
    assert!(!stderr(&o).contains("PolicyWalk steps"));
    // Its length is --burn-in + --samples: the shared iteration limit is refused, not ignored.
    for flag in ["--max-iterations", "--iterations"] {
        assert_one_line_error(
            &run(base.iter().chain([flag, "5"].iter())),
            &["does not apply to birl", "--samples"],
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Issue 18 (one result format): solve under a learned reward, evaluate any policy file, help.

/// [`TWO_STATE`] with the state features φ(0) = (1, 0), φ(1) = (0, 1) and initial mass on state 0.
const TWO_STATE_FEATURES: &str = r#"{
  "format": "apprentice.mdp/1", "states": 2, "actions": 2, "discount": 0.9,
  "transitions": [[[0, 1]], [[1, 1]], [[1, 1]], [[1, 1]]],
  "state_rewards": [0, 1], "initial": [1, 0], "features": [[1, 0], [0, 1]]
}"#;

/// `solve MODEL --reward R` solves the model under the learned reward, in each form, with the
/// optimal values worked out by hand on [`TWO_STATE_FEATURES`] (state 0: stay = action 0, move to
/// the absorbing state 1 = action 1; γ = 0.9; the model's own reward gives V* = (9, 10)):
/// - state rewards (1, 0): staying pays 1 forever, V*(0) = 1/(1 − 0.9) = 10 > 1 + 0.9·0, so
///   π*(0) = 0 and V* = (10, 0);
/// - state-action rewards (0, 5 | 0, 0): moving pays 5 once, staying only defers it
///   (0.9·V(0) < 5), so π*(0) = 1 and V* = (5, 0);
/// - linear weights (2, −1) = state rewards (2, −1): V*(1) = −10, staying gives 2/0.1 = 20, so
///   V* = (20, −10), π*(0) = 0.
///
/// The model needs no rewards of its own then; the solution records `reward_source`; a length
/// that does not fit the model and a linear reward on a model without features are one-line
/// errors naming the field.
#[test]
fn solve_under_a_learned_reward_in_every_form() {
    let dir = scratch("solve-reward");
    let w = World::json(&dir, "two.json", TWO_STATE_FEATURES);
    let mut bare = read_json(&w.mdp);
    bare.as_object_mut().unwrap().remove("state_rewards");
    let bare = write(&dir, "bare.json", bare.to_string());
    let reward = |name: &str, body: &str| -> String {
        let text = format!(r#"{{"format": "apprentice.reward/1", "method": "by-hand", {body}}}"#);
        write(&dir, name, text).to_str().unwrap().to_owned()
    };
    let cases = [
        (
            reward("state.json", r#""state_rewards": [1, 0]"#),
            "state",
            [10.0, 0.0],
            0,
        ),
        (
            reward(
                "rows.json",
                r#""reward_form": "state-action", "rewards": [0, 5, 0, 0]"#,
            ),
            "state-action",
            [5.0, 0.0],
            1,
        ),
        (
            reward(
                "linear.json",
                r#""reward_form": "linear", "weights": [2, -1], "state_rewards": [2, -1]"#,
            ),
            "linear",
            [20.0, -10.0],
            0,
        ),
    ];
    for (file, form, values, action) in &cases {
        for model in [w.mdp.as_str(), bare.to_str().unwrap()] {
            let s = run_json(&["solve", model, "--reward", file, "--method", "pi"]);
            let v = floats(&s["values"]);
            for (a, b) in v.iter().zip(values) {
                assert!((a - b).abs() < 1e-9, "{form}: {v:?} vs {values:?}");
            }
            assert_eq!(s["policy"][0], *action, "{form}");
            let source = s["reward_source"].as_str().unwrap();
            assert!(
                source.contains(file.as_str()) && source.contains(form),
                "{source}"
            );
        }
    }
    // Without --reward the model's own reward is solved and nothing is recorded.
    let own = run_json(&["solve", &w.mdp, "--method", "pi"]);
    assert!((floats(&own["values"])[0] - 9.0).abs() < 1e-9);
    assert!(own.get("reward_source").is_none());
    let long = reward("long.json", r#""state_rewards": [1, 0, 3]"#);
    run_err(
        &["solve", &w.mdp, "--reward", &long],
        &[
            "long.json",
            "`state_rewards` has 3 entries but the model has 2 states",
        ],
    );
    let rows = reward("short-rows.json", r#""rewards": [1, 0, 3]"#);
    run_err(
        &["solve", &w.mdp, "--reward", &rows],
        &["`rewards` has 3 entries but the model has 4 state-action rows"],
    );
    let plain = World::json(&dir, "plain.json", TWO_STATE);
    run_err(
        &["solve", &plain.mdp, "--reward", &cases[2].0],
        &["`weights`", "the model has none"],
    );
    let not_reward = w.file("not-reward.json");
    std::fs::write(
        &not_reward,
        r#"{"format": "apprentice.solution/1", "policy": [0, 0]}"#,
    )
    .unwrap();
    run_err(&["solve", &w.mdp, "--reward", &not_reward], &["`format`"]);
}

/// `evaluate` reads the policy of every kind of file, against values worked out by hand on
/// [`TWO_STATE_FEATURES`] (V(1) = 10 for every policy; initial mass on state 0, so J = V(0)):
/// - a reward file's `policy_probs` π(·|0) = (½, ½): V(0) = ½·0.9·V(0) + ½·0.9·10, so
///   V(0) = 4.5/0.55;
/// - its `mixture` 0.25·(stay) + 0.75·(move), a per-episode mixture: V = Σλᵢ V^{πᵢ} =
///   0.25·(0, 10) + 0.75·(9, 10) = (6.75, 10), and the same as the weighted sum of the
///   components evaluated separately from their own solution files;
/// - with `--stationarised`, its `policy_probs` π(·|0) = (0.25, 0.75):
///   V(0) = 0.225·V(0) + 6.75, so V(0) = 6.75/0.775.
#[test]
fn evaluate_reads_reward_files_and_their_mixtures() {
    let dir = scratch("evaluate-any");
    let w = World::json(&dir, "two.json", TWO_STATE_FEATURES);
    let file = |name: &str, text: &str| write(&dir, name, text).to_str().unwrap().to_owned();
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    let stochastic = file(
        "stochastic.json",
        r#"{"format": "apprentice.reward/1", "method": "by-hand", "state_rewards": [0, 1],
            "policy_probs": [[0.5, 0.5], [1, 0]]}"#,
    );
    let e = run_json(&["evaluate", &w.mdp, "--policy", &stochastic]);
    close(floats(&e["values"])[0], 4.5 / 0.55);
    close(e["objective"].as_f64().unwrap(), 4.5 / 0.55);
    assert_eq!(e["policy_kind"], "stochastic");
    let mixture = file(
        "mixture.json",
        r#"{"format": "apprentice.reward/1", "method": "by-hand", "state_rewards": [0, 1],
            "policy_probs": [[0.25, 0.75], [1, 0]],
            "mixture": [{"weight": 0.25, "policy_probs": [[1, 0], [1, 0]]},
                        {"weight": 0.75, "policy_probs": [[0, 1], [1, 0]]}]}"#,
    );
    let e = run_json(&["evaluate", &w.mdp, "--policy", &mixture]);
    assert_eq!(e["policy_kind"], "mixture");
    let v = floats(&e["values"]);
    close(v[0], 6.75);
    close(v[1], 10.0);
    let mut weighted = 0.0;
    for (weight, policy) in [(0.25, "[0, 0]"), (0.75, "[1, 0]")] {
        let name = format!("component-{weight}.json");
        let text = format!(r#"{{"format": "apprentice.solution/1", "policy": {policy}}}"#);
        let c = run_json(&["evaluate", &w.mdp, "--policy", &file(&name, &text)]);
        weighted += weight * c["objective"].as_f64().unwrap();
    }
    close(e["objective"].as_f64().unwrap(), weighted);
    let s = run_json(&["evaluate", &w.mdp, "--policy", &mixture, "--stationarised"]);
    close(s["objective"].as_f64().unwrap(), 6.75 / 0.775);
    run_err(
        &[
            "evaluate",
            &w.mdp,
            "--policy",
            &stochastic,
            "--stationarised",
        ],
        &["--stationarised", "mixture"],
    );
    let unknown = file("unknown.json", r#"{"format": "apprentice.demos/1"}"#);
    run_err(&["evaluate", &w.mdp, "--policy", &unknown], &["`format`"]);
}

/// An `irl projection` reward file and an `imitate bc` output are evaluated as they are. The
/// mixture's value `J(mix) = Σλᵢ J(πᵢ)` from `evaluate` is what the file's own `evd` says:
/// `evd = J* − J(mix)` with `J* = ρᵀV*_0` from `solve` (backward induction over the world's
/// horizon 20), to 1e-9. On IL2 UniformCliff (T = 5) exact BC's policy costs 0 (it copies the
/// expert, which always takes the free action 0 in state 0), so `evaluate`'s return is
/// `−cost = 0`, the `imitation.cost` the file records.
#[test]
fn evaluate_reads_irl_and_imitation_outputs() {
    let dir = scratch("evaluate-outputs");
    let w = World::env_as(&dir, "mg", &["macro-gridworld", "--size", "4"])
        .solved(&["--problem", "discounted"]);
    let reward = w.file("projection.json");
    run_ok(&[
        "-q",
        "irl",
        "projection",
        "--mdp",
        &w.mdp,
        "--policy",
        &w.sol,
        "--out",
        &reward,
    ]);
    let r = read_json(&reward);
    assert!(r["mixture"].is_array());
    let e = run_json(&["evaluate", &w.mdp, "--policy", &reward]);
    assert_eq!(e["policy_kind"], "mixture");
    assert_eq!(e["problem"], "finite-horizon");
    let mdp = io::read_mdp(&w.mdp).unwrap().mdp;
    let optimal = run_json(&["solve", &w.mdp]);
    let j_star: f64 = mdp
        .initial()
        .iter()
        .zip(floats(&optimal["values"]))
        .map(|(p, v)| p * v)
        .sum();
    let evd = r["evd"].as_f64().unwrap();
    let j = e["objective"].as_f64().unwrap();
    assert!(
        (evd - (j_star - j)).abs() <= 1e-9 * j_star.abs().max(1.0),
        "evd {evd} vs J* − J = {}",
        j_star - j
    );

    let cliff = World::env_as(&dir, "il2", &["uniform-cliff", "--horizon", "5"]);
    let bc = cliff.file("bc.json");
    run_ok(&["imitate", "bc", "--mdp", &cliff.mdp, "--out", &bc]);
    let cost = read_json(&bc)["imitation"]["cost"].as_f64().unwrap();
    assert_eq!(cost, 0.0);
    let e = run_json(&["evaluate", &cliff.mdp, "--policy", &bc]);
    assert!(
        (e["objective"].as_f64().unwrap() + cost).abs() < 1e-12,
        "{e}"
    );
}

/// The top-level `--help` names every planner, IRL method and imitation method; no help text
/// of `solve`, `evaluate`, `env`, `compare`, `sample` or `report` names a source file.
#[test]
fn help_names_every_method_and_no_source_file() {
    let top = String::from_utf8(run_ok(&["--help"]).stdout).unwrap();
    for method in [
        "vi",
        "gs",
        "pi",
        "mpi",
        "lp",
        "soft",
        "backward",
        "ng-russell",
        "projection",
        "max-margin",
        "mwal",
        "maxent",
        "mce",
        "mlirl",
        "birl",
        "bc",
        "forward",
        "smile",
        "searn",
        "dagger",
        "aggrevate",
    ] {
        assert!(
            top.split(|c: char| !(c.is_alphanumeric() || c == '-'))
                .any(|w| w == method),
            "--help does not name {method}:\n{top}"
        );
    }
    let mut texts = vec![top];
    for sub in [
        "solve", "evaluate", "certify", "env", "compare", "sample", "report", "irl", "imitate",
    ] {
        texts.push(String::from_utf8(run_ok(&[sub, "--help"]).stdout).unwrap());
    }
    for method in [
        "ng-russell",
        "projection",
        "max-margin",
        "mwal",
        "maxent",
        "mce",
        "mlirl",
        "birl",
    ] {
        texts.push(String::from_utf8(run_ok(&["irl", method, "--help"]).stdout).unwrap());
    }
    let worlds = String::from_utf8(run_ok(&["env", "--help"]).stdout).unwrap();
    for line in worlds
        .lines()
        .filter(|l| l.starts_with("  ") && !l.trim_start().starts_with('-'))
    {
        if let Some(world) = line.split_whitespace().next() {
            if world != "help" {
                texts.push(String::from_utf8(run_ok(&["env", world, "--help"]).stdout).unwrap());
            }
        }
    }
    for t in &texts {
        assert!(!t.contains("src/") && !t.contains(".rs"), "{t}");
    }
}

/// `certify` on the two-state model by hand (`TWO_STATE`: state 1 absorbing with reward 1,
/// γ = 0.9, so `V*(1) = 10` and `V*(0) = 0.9·10 = 9`, optimal action 1 at state 0):
/// - the exact values certify at 1e-9 (their bound is rounding only);
/// - values shifted by `c = 1` are off by exactly 1, and MacQueen's bound is exactly `c` here
///   (`T(v + c) − (v + c) = −(1−γ)c` everywhere), so the bound is in `[1, 1 + 1e-9]` and a
///   tolerance 0.5 fails with exit 1 — after the file is written;
/// - the policy "stay" (action 0 everywhere) loses exactly `V*(0) − 0 = 9` at state 0, and its
///   certified loss bound is `U*(0) − L_π(0) = 9 − 0` (hand computation in the test's comments).
#[test]
fn certify_checks_any_values_and_policies() {
    let dir = scratch("certify-by-hand");
    let w = World::json(&dir, "two.json", TWO_STATE);
    let exact = write(&dir, "exact.json", "[9, 10]");
    let exact = exact.to_str().unwrap();
    let c = run_json(&["certify", &w.mdp, "--values", exact, "--tolerance", "1e-9"]);
    assert_eq!(c["format"], "apprentice.certificate/1");
    assert!(c["bound"].as_f64().unwrap() <= 1e-12, "{c}");
    assert_eq!(c["certified"], true);
    assert_eq!(c["greedy_policy"][0], 1);
    // Shifted by 1.
    let shifted = write(&dir, "shifted.json", "[10, 11]");
    let out = w.file("shifted-cert.json");
    run_err(
        &[
            "certify",
            &w.mdp,
            "--values",
            shifted.to_str().unwrap(),
            "--tolerance",
            "0.5",
            "--out",
            &out,
        ],
        &["not certified", "tolerance"],
    );
    let c = read_json(&out);
    let b = c["bound"].as_f64().unwrap();
    assert!((1.0..=1.0 + 1e-9).contains(&b), "bound {b}");
    assert_eq!(c["certified"], false);
    // The policy that stays: T_π v = (0.9·9, 1 + 0.9·10) = (8.1, 10), Δ_π = (−0.9, 0),
    // L_π = T_π v + 9·min Δ_π = (0, 1.9), U* = (9, 10): loss bound max(9 − 0, 10 − 1.9) = 9.
    let stay = write(&dir, "stay.json", "[0, 0]");
    let c = json(&run([
        "certify",
        &w.mdp,
        "--values",
        exact,
        "--policy",
        stay.to_str().unwrap(),
    ]));
    let loss = c["policy_loss_bound"].as_f64().unwrap();
    assert!((9.0..=9.0 + 1e-9).contains(&loss), "loss bound {loss}");
    // The optimal policy from our own solution file: loss bound within rounding.
    let w = w.solved(&["--method", "pi"]);
    let c = run_json(&[
        "certify",
        &w.mdp,
        "--values",
        &w.sol,
        "--policy",
        &w.sol,
        "--tolerance",
        "1e-9",
    ]);
    assert!(c["policy_loss_bound"].as_f64().unwrap() <= 1e-9, "{c}");
}

/// Values from other programs: a `.npy` vector of a solved Garnet certifies with the same
/// bound as the solution file it was copied from (same numbers, same sweep), and bad inputs —
/// wrong length, NaN, an action out of range, a horizon model — fail with one line naming them.
#[test]
fn certify_reads_npy_and_refuses_bad_inputs() {
    let dir = scratch("certify-npy");
    let w = World::env(
        &dir,
        &[
            "garnet",
            "--states",
            "50",
            "--actions",
            "3",
            "--branching",
            "4",
            "--seed",
            "3",
        ],
    )
    .solved(&["--tolerance", "1e-10"]);
    let values = floats(&read_json(&w.sol)["values"]);
    let npy_path = write(&dir, "v.npy", f64s(&values));
    let a = run_json(&["certify", &w.mdp, "--values", &w.sol]);
    let b = run_json(&[
        "certify",
        &w.mdp,
        "--values",
        npy_path.to_str().unwrap(),
        "--tolerance",
        "1e-8",
    ]);
    assert_eq!(a["bound"], b["bound"]);
    assert!(b["bound"].as_f64().unwrap() <= 1e-8);
    let short = write(&dir, "short.json", "[1, 2]");
    run_err(
        &["certify", &w.mdp, "--values", short.to_str().unwrap()],
        &["values", "50", "2"],
    );
    let mut nan = values.clone();
    nan[7] = f64::NAN;
    let nan = write(&dir, "nan.npy", f64s(&nan));
    run_err(
        &["certify", &w.mdp, "--values", nan.to_str().unwrap()],
        &["non-finite", "7"],
    );
    let bad_policy = write(
        &dir,
        "p.npy",
        npy(&[50], (0..50).map(|s| if s == 4 { 9i64 } else { 0 })),
    );
    run_err(
        &[
            "certify",
            &w.mdp,
            "--values",
            &w.sol,
            "--policy",
            bad_policy.to_str().unwrap(),
        ],
        &["action 9", "state 4"],
    );
    let h = World::env(&dir, &["start-cliff"]);
    let n = read_json(&h.mdp)["states"].as_u64().unwrap() as usize;
    let zeros = write(&dir, "zeros.json", format!("{:?}", vec![0.0; n]));
    run_err(
        &["certify", &h.mdp, "--values", zeros.to_str().unwrap()],
        &["horizon"],
    );
}

/// Issue 18 (CLI by family): each `irl` method is a subcommand with only its family's flags, so
/// a flag of another family is a usage error (status 2) naming it rather than silently
/// ignored — `--lambda` (the Ng–Russell LP) given to projection, `--epsilon` (apprenticeship)
/// to ng-russell, `--l2` (entropy, mlirl) to mwal — and `--max-iterations` is documented per
/// family: rounds for the apprenticeship methods ("exactly" for mwal), L-BFGS iterations for
/// maxent/mce, refused by birl.
#[test]
fn irl_flags_belong_to_their_family() {
    for (method, flag) in [
        ("projection", "--lambda"),
        ("ng-russell", "--epsilon"),
        ("mwal", "--l2"),
        ("maxent", "--rmax"),
    ] {
        let o = run([
            "irl", method, "--mdp", "m.json", "--policy", "p.json", flag, "1",
        ]);
        assert_eq!(o.status.code(), Some(2), "{method} {flag}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{method} {flag}: {}", stderr(&o));
    }
    let help = |method: &str| {
        let o = run(["irl", method, "--help"]);
        assert_ok(&o);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert!(help("mwal").contains("mwal exactly"));
    assert!(help("mce").contains("L-BFGS"));
    assert!(help("birl").contains("Not birl"));
    assert!(!help("projection").contains("--lambda"));
    let top = help("ng-russell");
    assert!(top.contains("--lambda") && top.contains("--lp-backend") && !top.contains("--l2"));
}

/// A 3-state cycle `0 → 1 → 2 → 0` (both actions move on), horizon 5, undiscounted, start 0;
/// costs (= −rewards, binary fractions, exact in f64): state 0 (0.5, 0.25), state 1 (0.125, 1),
/// state 2 (0.75, 0.0625). The optimal policy is (1, 0, 1) with `J* = 0.25 + 0.125 + 0.0625 +
/// 0.25 + 0.125 = 0.8125` (actions do not change the path 0, 1, 2, 0, 1).
const CYCLE3: &str = r#"{"format": "apprentice.mdp/1", "states": 3, "actions": 2, "discount": 1.0,
  "horizon": 5, "initial": [1, 0, 0],
  "transitions": [[[1, 1.0]], [[1, 1.0]], [[2, 1.0]], [[2, 1.0]], [[0, 1.0]], [[0, 1.0]]],
  "rewards": [-0.5, -0.25, -0.125, -1.0, -0.75, -0.0625]}"#;

/// One demonstration of the deterministic policy (0, 1, 0), which acts in every state within
/// the horizon (pairs (0,0), (1,1), (2,0), (0,0), (1,1)).
const CYCLE3_DEMOS: &str = "{\"format\": \"apprentice.demos/1\"}\n{\"states\": [0, 1, 2, 0, 1, 2], \"actions\": [0, 1, 0, 0, 1]}\n";

/// `imitate bc --demos`: behaviour cloning from a user's demonstrations reproduces the
/// demonstrated deterministic policy (0, 1, 0) — not the optimal (1, 0, 1) the reference expert
/// would have taught — since the majority label of every state is its demonstrated action.
/// Expected values by hand on [`CYCLE3`]: `J(π̂) = 0.5 + 1 + 0.75 + 0.5 + 1 = 3.75`; the reference
/// is the optimal policy (`J* = 0.8125`), which π̂ contradicts at every step, so `ε_t = 1`,
/// `ε = 1`, `refined_bound = J* + (5+4+3+2+1) = 15.8125`, `bound = J* + T²ε = 25.8125`;
/// `labels` (expert answers) is 0 and `demo_pairs` 5. The
/// file's `cost` equals the `J(pi_hat)` on stderr and minus the `objective` (a reward) that
/// `apprentice evaluate` computes exactly for the written policy: the sign convention.
/// `--episodes` with `--demos` and `--demos` with another method are one-line errors.
#[test]
fn imitate_bc_from_demos_reproduces_the_demonstrated_policy() {
    let dir = scratch("imitate-bc-demos");
    let m = write(&dir, "cycle.json", CYCLE3);
    let d = write(&dir, "demos.jsonl", CYCLE3_DEMOS);
    let out = dir.join("bc.json");
    let (m, d, o_path) = (
        m.to_str().unwrap(),
        d.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let o = run(["imitate", "bc", "--mdp", m, "--demos", d, "--out", o_path]);
    assert_ok(&o);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(file["policy"], serde_json::json!([0, 1, 0]));
    let i = &file["imitation"];
    assert_eq!(i["cost"], 3.75);
    assert_eq!(i["expert_cost"], 0.8125);
    assert_eq!(i["epsilon"], 1.0);
    assert_eq!(i["refined_bound"], 15.8125);
    assert_eq!(i["bound"], 25.8125);
    // The reference expert is evaluated, never asked: its answers are 0, the data 5 pairs.
    assert_eq!(i["labels"], 0);
    assert_eq!(i["data"], "demonstrations");
    assert_eq!(i["demo_trajectories"], 1);
    assert_eq!(i["demo_pairs"], 5);
    assert!(
        stderr(&o).contains("J(pi_hat) = 3.75, J(pi*) = 0.8125"),
        "{}",
        stderr(&o)
    );
    let e = run(["evaluate", m, "--policy", o_path]);
    assert_ok(&e);
    assert!((json(&e)["objective"].as_f64().unwrap() + 3.75).abs() < 1e-12);
    assert_one_line_error(
        &run([
            "imitate",
            "bc",
            "--mdp",
            m,
            "--demos",
            d,
            "--episodes",
            "3",
            "--out",
            "-",
        ]),
        &["--episodes", "--demos"],
    );
    assert_one_line_error(
        &run(["imitate", "smile", "--mdp", m, "--demos", d, "--out", "-"]),
        &["--demos", "bc and dagger"],
    );
}

/// `imitate dagger --demos`: the demonstrations seed the aggregated data set (`D_0`), the
/// expert (`--expert`, required: without it one line names the flag) labels every round. By
/// hand on [`CYCLE3`] with the optimal expert (1, 0, 1), exact data, one round, β_1 = 1:
/// `π̂_1` is Follow-the-Leader on `D_0` alone, the demonstrated (0, 1, 0), so the iterates'
/// mixture costs `J(π̂_1) = 3.75` (unseeded, `π̂_1` would be uniform: 2.28125). Round 1 adds the
/// expert's 0-1 loss on its own path (weights 2/5, 2/5, 1/5 on states 0, 1, 2): at every state
/// the two actions then tie (state 0: 2/5 each; 1: 2/5; 2: 1/5), so `π̂_2 = (0, 0, 0)` (ties →
/// lowest action) with `J = 0.5 + 0.125 + 0.75 + 0.5 + 0.125 = 2`, better on (exact) validation
/// than `π̂_1`: the written policy. `labels` = 5 exact expert answers (one per step on the
/// expert's deterministic path). The file's numbers are those printed on stderr.
#[test]
fn imitate_dagger_from_demos_seeds_the_aggregated_data() {
    let dir = scratch("imitate-dagger-demos");
    let m = write(&dir, "cycle.json", CYCLE3);
    let d = write(&dir, "demos.jsonl", CYCLE3_DEMOS);
    let s = write(
        &dir,
        "expert.json",
        r#"{"format": "apprentice.solution/1", "policy": [1, 0, 1]}"#,
    );
    let (m, d, s) = (
        m.to_str().unwrap(),
        d.to_str().unwrap(),
        s.to_str().unwrap(),
    );
    assert_one_line_error(
        &run(["imitate", "dagger", "--mdp", m, "--demos", d, "--out", "-"]),
        &["--expert", "--demos"],
    );
    let o = run([
        "imitate",
        "dagger",
        "--mdp",
        m,
        "--demos",
        d,
        "--expert",
        s,
        "--max-iterations",
        "1",
        "--out",
        "-",
    ]);
    assert_ok(&o);
    let file = json(&o);
    assert_eq!(file["policy"], serde_json::json!([0, 0, 0]));
    let i = &file["imitation"];
    assert_eq!(i["mixture_cost"], 3.75);
    assert_eq!(i["cost"], 2.0);
    assert_eq!(i["expert_cost"], 0.8125);
    assert_eq!(i["labels"], 5);
    assert_eq!(i["demo_pairs"], 5);
    assert_eq!(i["data"], "exact");
    assert!(i["mixture_cost"].as_f64().unwrap() <= i["bound"].as_f64().unwrap());
    let e = stderr(&o);
    assert!(e.contains("J(pi_hat) = 2, J(pi*) = 0.8125"), "{e}");
    assert!(e.contains("mixture_cost = 3.75"), "{e}");
    assert!(
        e.contains(&format!("bound = {}", i["bound"].as_f64().unwrap())),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Issue 12, item 6: the theory families on the command line.

/// Runs `apprentice --quiet ARGS... --out -` and returns its `imitation` metrics.
fn imitation_metrics(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["--quiet"];
    all.extend(args);
    all.extend(["--out", "-"]);
    run_json(&all)["imitation"].clone()
}

/// `metrics[key]` as a number.
fn metric(metrics: &serde_json::Value, key: &str) -> f64 {
    metrics[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {metrics}"))
}

/// A number as printed in a table of the docs, with half a unit of its last printed digit
/// (`3.5992e-3` → 0.5e-4·1e-3, `0.4` → 0.05): the tolerance of "the docs print this value".
fn printed(text: &str) -> (f64, f64) {
    let t = text.trim().trim_matches('*');
    let value: f64 = t
        .parse()
        .unwrap_or_else(|_| panic!("`{t}` is not a number"));
    let (mantissa, exp) = match t.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap()),
        None => (t, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    (value, 0.5 * 10f64.powi(exp - decimals))
}

/// Least-squares slope of ln y against ln x.
fn log_log_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let (lx, ly): (Vec<f64>, Vec<f64>) = xs.iter().zip(ys).map(|(x, y)| (x.ln(), y.ln())).unzip();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// `a` and `b` agree to `rel` relative (with an absolute floor of `rel` for values near 0).
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

/// docs/compounding-errors.md, "From the command line": the commands it shows reproduce every
/// number of the page and IL1/IL5 of docs/theory.md §2.1/§2.6. Expected values are the closed
/// forms of docs/theory.md, evaluated here term by term (not by the library): with ε = 1e-4,
/// BC on IL2 `J − J* = Σ_{t=1}^T (1 − (1−ε)^t)` (still at g with probability (1−ε)^{t−1}, then
/// paying ε; at b paying 1, where BC answers action 1), Forward Training on IL3 `Tε` (error ε
/// at every step, each costing exactly 1), on IL3′ `Σ_{t=1}^T (1 − (1−ε)^{t−1})` (absorbed at
/// b), and the DAgger mixture on IL2 `(T/2)/10` (the first iterate is uniform, ½ per step in
/// both states; the nine others are the expert). IL1 (T = 20, ε = 0.004, error p = Tε at s0):
/// `J = pT = T²ε` = the refined bound = the crude bound. IL5 (env's defaults T = 20, p = 0.05,
/// c_A = 0.1): with `n_t = (1 − pq)^{t−1}`, `J(q) = Σ_t n_t(1−p)(1−q)c_A + (1 − n_t)`; DAgger's
/// decision after the last round is q = 1, `J(1) = T − (1 − (1−p)^T)/p = 7.1697`, its written
/// policy the uniform first iterate `J(½)` (the best on validation), its mixture
/// `(J(½) + 9·J(1))/10`; AggreVaTe's is q = 0, `J(0) = T(1−p)c_A = 1.9`, mixture
/// `(J(½) + 9·J(0))/10`; DAgger with `--full-state` learns the expert (J = 0, mixture J(½)/10).
/// Tolerance: these are exact dynamic programmes over ≤ 4 rows and T ≤ 128 steps, whose
/// rounding error is below T²·4·2⁻⁵² ≈ 1.5e-11 against values ≥ 8e-4, so 1e-9 relative; the
/// docs' printed numbers are checked to half a unit of their last printed digit.
#[test]
fn compounding_error_numbers_from_the_command_line() {
    let dir = scratch("compounding-cli");
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/compounding-errors.md"),
    )
    .unwrap();
    let eps = 1e-4f64;
    let ts = [8usize, 16, 32, 64, 128];
    let mut cli: Vec<[f64; 4]> = Vec::new();
    let mut exact: Vec<[f64; 4]> = Vec::new();
    for &t in &ts {
        let h = t.to_string();
        let il2 = World::env_as(&dir, "il2", &["uniform-cliff", "--horizon", &h]);
        let il3 = World::env_as(&dir, "il3", &["recovery-chain", "--horizon", &h]);
        let il3b = World::env_as(&dir, "il3b", &["absorbing-cliff", "--horizon", &h]);
        let excess = |m: &serde_json::Value, key: &str| metric(m, key) - metric(m, "expert_cost");
        let bc = imitation_metrics(&[
            "imitate",
            "bc",
            "--mdp",
            &il2.mdp,
            "--learner",
            "controlled-error",
            "--epsilon",
            "1e-4,0",
            "--unlabelled",
            "1",
        ]);
        let fw3 = imitation_metrics(&[
            "imitate",
            "forward",
            "--mdp",
            &il3.mdp,
            "--learner",
            "controlled-error",
            "--epsilon",
            "1e-4",
        ]);
        let fw3b = imitation_metrics(&[
            "imitate",
            "forward",
            "--mdp",
            &il3b.mdp,
            "--learner",
            "controlled-error",
            "--epsilon",
            "1e-4,0",
        ]);
        let dagger = imitation_metrics(&["imitate", "dagger", "--mdp", &il2.mdp]);
        assert_eq!(metric(&bc, "expert_cost"), 0.0);
        cli.push([
            excess(&bc, "cost"),
            excess(&fw3, "cost"),
            excess(&fw3b, "cost"),
            excess(&dagger, "mixture_cost"),
        ]);
        let tf = t as f64;
        exact.push([
            (1..=t).map(|k| 1.0 - (1.0 - eps).powi(k as i32)).sum(),
            tf * eps,
            (1..=t).map(|k| 1.0 - (1.0 - eps).powi(k as i32 - 1)).sum(),
            tf / 2.0 / 10.0,
        ]);
    }
    for (i, (c, e)) in cli.iter().zip(&exact).enumerate() {
        for k in 0..4 {
            assert!(
                close(c[k], e[k], 1e-9),
                "T = {}, column {k}: CLI {} vs closed form {}",
                ts[i],
                c[k],
                e[k]
            );
        }
    }
    // The table of the page, cell by cell, to its printed precision.
    let rows: Vec<&str> = doc
        .lines()
        .skip_while(|l| !l.starts_with("| T | BC on IL2"))
        .skip(2)
        .take(ts.len() + 1)
        .collect();
    assert_eq!(
        rows.len(),
        ts.len() + 1,
        "the table of docs/compounding-errors.md"
    );
    for (i, row) in rows[..ts.len()].iter().enumerate() {
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        assert_eq!(cells[0], ts[i].to_string());
        for k in 0..4 {
            let (v, tol) = printed(cells[k + 1]);
            assert!(
                (cli[i][k] - v).abs() <= tol * (1.0 + 1e-9),
                "docs print {} at T = {}, column {k}; the CLI gives {}",
                cells[k + 1],
                ts[i],
                cli[i][k]
            );
        }
    }
    // The slopes: the page's bold row (3 decimals) and its shell comment (5 decimals).
    let x: Vec<f64> = ts.iter().map(|&t| t as f64).collect();
    let slopes: Vec<f64> = (0..4)
        .map(|k| log_log_slope(&x, &cli.iter().map(|c| c[k]).collect::<Vec<_>>()))
        .collect();
    for k in 0..4 {
        let e = log_log_slope(&x, &exact.iter().map(|c| c[k]).collect::<Vec<_>>());
        assert!(close(slopes[k], e, 1e-9), "slope {k}: {} vs {e}", slopes[k]);
    }
    let bold: Vec<&str> = rows[ts.len()]
        .trim_matches('|')
        .split('|')
        .skip(1)
        .collect();
    for k in 0..4 {
        let (v, tol) = printed(bold[k]);
        assert!(
            (slopes[k] - v).abs() <= tol,
            "bold slope {} vs {}",
            bold[k],
            slopes[k]
        );
    }
    let five = format!(
        "{:.5} {:.5} {:.5} {:.5}",
        slopes[0], slopes[1], slopes[2], slopes[3]
    );
    assert_eq!(five, "1.96037 1.00000 2.04192 1.00000");
    assert!(doc.contains(&format!("slopes of ln(J − J*) against ln T: {five}")));

    // IL1 StartCliff, T = 20, ε = 0.004: the bound is attained.
    let il1 = World::env_as(&dir, "il1", &["start-cliff", "--horizon", "20"]);
    assert!(doc.contains("--learner controlled-error --epsilon 0.08,0,0"));
    let bc1 = imitation_metrics(&[
        "imitate",
        "bc",
        "--mdp",
        &il1.mdp,
        "--learner",
        "controlled-error",
        "--epsilon",
        "0.08,0,0",
    ]);
    let (t, e) = (20.0f64, 0.004f64);
    let tol = 1e-12 * t * t;
    assert_eq!(metric(&bc1, "expert_cost"), 0.0);
    assert!((metric(&bc1, "cost") - t * t * e).abs() <= tol, "{bc1}");
    assert!((metric(&bc1, "refined_bound") - metric(&bc1, "cost")).abs() <= tol);
    assert!((metric(&bc1, "bound") - metric(&bc1, "cost")).abs() <= tol);
    assert!((metric(&bc1, "epsilon") - e).abs() <= 1e-15);
    assert_eq!(bc1["learner_error"], serde_json::json!([0.08, 0.0, 0.0]));

    // IL5 AliasedCliffEdge with env's defaults.
    let il5 = World::env_as(&dir, "il5", &["aliased-cliff-edge"]);
    let file = read_json(&il5.mdp);
    assert_eq!(file["horizon"], 20);
    assert_eq!(file["observations"], serde_json::json!([0, 0, 1]));
    assert_eq!(file["initial"], serde_json::json!([0.95, 0.05, 0.0]));
    assert_eq!(file["rewards"][1], -0.1);
    let (t, p, c_a) = (20usize, 0.05f64, 0.1f64);
    let j = |q: f64| -> f64 {
        (1..=t)
            .map(|k| {
                let n_t = (1.0 - p * q).powi(k as i32 - 1);
                n_t * (1.0 - p) * (1.0 - q) * c_a + (1.0 - n_t)
            })
            .sum()
    };
    let j1 = t as f64 - (1.0 - (1.0 - p).powi(t as i32)) / p;
    assert!(close(j(1.0), j1, 1e-12));
    let dagger = imitation_metrics(&["imitate", "dagger", "--mdp", &il5.mdp]);
    let aggrevate = imitation_metrics(&["imitate", "aggrevate", "--mdp", &il5.mdp]);
    let full = imitation_metrics(&["imitate", "dagger", "--mdp", &il5.mdp, "--full-state"]);
    assert_eq!(dagger["observations"], 2);
    assert_eq!(full["observations"], 3);
    for (name, m, key, want) in [
        ("dagger", &dagger, "final_cost", j1),
        ("dagger", &dagger, "cost", j(0.5)),
        (
            "dagger",
            &dagger,
            "mixture_cost",
            (j(0.5) + 9.0 * j1) / 10.0,
        ),
        ("aggrevate", &aggrevate, "final_cost", j(0.0)),
        ("aggrevate", &aggrevate, "cost", j(0.0)),
        (
            "aggrevate",
            &aggrevate,
            "mixture_cost",
            (j(0.5) + 9.0 * j(0.0)) / 10.0,
        ),
        ("full-state dagger", &full, "cost", 0.0),
        ("full-state dagger", &full, "final_cost", 0.0),
        ("full-state dagger", &full, "mixture_cost", j(0.5) / 10.0),
    ] {
        assert!(
            close(metric(m, key), want, 1e-9),
            "{name} {key}: {} vs {want}",
            metric(m, key)
        );
        assert_eq!(metric(m, "expert_cost"), 0.0);
    }
    assert!(close(j(0.0), 1.9, 1e-12));
    // The numbers as the page prints them.
    for (printed_text, value) in [
        ("7.1697", j1),
        ("1.900", j(0.0)),
        ("4.8624", j(0.5)),
        ("6.9390", (j(0.5) + 9.0 * j1) / 10.0),
    ] {
        assert!(doc.contains(printed_text), "{printed_text}");
        let (v, tol) = printed(printed_text);
        assert!((value - v).abs() <= tol, "{printed_text} vs {value}");
    }
}

/// The observation map of a model file is what the learner sees: on IL5 written as `.npz`
/// (states A and B share observation 0) every imitation method writes equal rows for A and B,
/// and `--full-state` lets DAgger tell them apart (its written policy has J = 0, derived in
/// `compounding_error_numbers_from_the_command_line`, which on A and B forces the expert's
/// A → 0 (else it pays c_A) and B → 1 (else it crashes)). IL4's file holds `[0, 0]`
/// and T = 20 (docs/theory.md §2.5). `env start-cliff --horizon 20` works with its default ε
/// (10⁻⁴, capped at 1/T: at T = 20000 the default is 5e-5 and still valid), while an explicit
/// ε = 0.1 violates Tε ≤ 1 and the message names `epsilon`. Bad flags and bad maps exit 1
/// with one line naming the problem.
#[test]
fn imitate_honours_observations_and_rejects_bad_learner_flags() {
    let dir = scratch("imitate-observations");
    let npz = dir.join("il5.npz");
    let npz = npz.to_str().unwrap();
    run_ok(&["env", "aliased-cliff-edge", "--out", npz]);
    for method in ["bc", "forward", "smile", "searn", "dagger", "aggrevate"] {
        let doc = run_json(&["--quiet", "imitate", method, "--mdp", npz, "--out", "-"]);
        let probs = &doc["policy_probs"];
        let rows: Vec<&serde_json::Value> = if method == "forward" {
            probs.as_array().unwrap().iter().collect()
        } else {
            vec![probs]
        };
        for r in rows {
            assert_eq!(r[0], r[1], "{method}: A and B share an observation: {r}");
        }
        assert_eq!(doc["imitation"]["observations"], 2, "{method}");
    }
    let full = run_json(&[
        "--quiet",
        "imitate",
        "dagger",
        "--mdp",
        npz,
        "--full-state",
        "--out",
        "-",
    ]);
    // A → 0, B → 1 (X, where every action costs 1, may be left uniform: the first iterate of
    // cost 0 was trained on the expert's own roll-in, which never reaches X).
    assert_eq!(full["policy_probs"][0], serde_json::json!([1.0, 0.0]));
    assert_eq!(full["policy_probs"][1], serde_json::json!([0.0, 1.0]));
    let il4 = World::env(&dir, &["oscillator"]);
    let f = read_json(&il4.mdp);
    assert_eq!(
        (&f["horizon"], &f["observations"]),
        (&serde_json::json!(20), &serde_json::json!([0, 0]))
    );
    run_ok(&[
        "env",
        "start-cliff",
        "--horizon",
        "20",
        "--out",
        &il4.file("il1.json"),
    ]);
    run_ok(&[
        "env",
        "start-cliff",
        "--horizon",
        "20000",
        "--out",
        &il4.file("il1b.json"),
    ]);
    run_err(
        &[
            "env",
            "start-cliff",
            "--horizon",
            "20",
            "--epsilon",
            "0.1",
            "--out",
            &il4.file("x.json"),
        ],
        &["epsilon", "Tε ≤ 1"],
    );

    let il2 = World::env_as(&dir, "il2", &["uniform-cliff", "--horizon", "5"]);
    let m = il2.mdp.as_str();
    let ce = ["--learner", "controlled-error"];
    for (method, extra, needles) in [
        ("bc", &ce[..], &["--epsilon"][..]),
        (
            "bc",
            &[&ce[..], &["--epsilon", "1.5"]].concat()[..],
            &["--epsilon", "1.5", "[0, 1]"],
        ),
        (
            "bc",
            &[&ce[..], &["--epsilon", "x"]].concat()[..],
            &["--epsilon", "`x`"],
        ),
        (
            "forward",
            &[&ce[..], &["--epsilon", "0.1,0.2,0.3"]].concat()[..],
            &["3 values", "2 observations"],
        ),
        (
            "bc",
            &["--epsilon", "0.1"][..],
            &["--epsilon", "controlled-error"],
        ),
        (
            "dagger",
            &ce[..],
            &["controlled-error", "ftl, hedge or ogd"],
        ),
        (
            "bc",
            &["--learner", "hedge"][..],
            &["hedge", "majority or controlled-error"],
        ),
        (
            "searn",
            &["--learner", "majority"][..],
            &["searn", "cost-sensitive"],
        ),
        (
            "bc",
            &["--unlabelled", "2"][..],
            &["--unlabelled", "action 2", "observation 0"],
        ),
        (
            "bc",
            &["--unlabelled", "left"][..],
            &["--unlabelled", "`left`"],
        ),
        (
            "dagger",
            &["--unlabelled", "1"][..],
            &["--unlabelled", "bc, forward"],
        ),
    ] {
        let mut args = vec!["imitate", method, "--mdp", m];
        args.extend(extra);
        args.extend(["--out", "-"]);
        run_err(&args, needles);
    }
    // Bad observation maps in JSON and .npz files.
    let text = std::fs::read_to_string(&il2.mdp).unwrap();
    for (obs, needles) in [
        ("[0]", &["observations", "length 1, expected 2"][..]),
        ("[0, 2]", &["`observations`[1] is 2"][..]),
        ("[1, 1]", &["observations", "observation 0"][..]),
    ] {
        let bad = text.replace(
            "\"observations\": [0, 1]",
            &format!("\"observations\": {obs}"),
        );
        assert_ne!(bad, text);
        let w = World::json(&dir, "bad.json", &bad);
        run_err(&["imitate", "bc", "--mdp", &w.mdp, "--out", "-"], needles);
    }
    let mut members = example_members();
    set(&mut members, "observations", npy(&[2], [0i64, 0]));
    let bad = write(&dir, "bad.npz", stored(&members));
    run_err(
        &["solve", bad.to_str().unwrap(), "--out", "-"],
        &["observations", "length 2, expected 3"],
    );
    set(&mut members, "observations", npy(&[3], [0i64, -1, 1]));
    let bad = write(&dir, "bad.npz", stored(&members));
    run_err(
        &["solve", bad.to_str().unwrap(), "--out", "-"],
        &["`observations`[1]", "negative"],
    );
}

/// Big-endian bytes of PETSc `int32`s and `float64`s, by hand from the layout of
/// docs/formats.md ("PETSc binary files").
fn petsc_bytes(ints: &[i32], floats: &[f64]) -> Vec<u8> {
    let mut b: Vec<u8> = ints.iter().flat_map(|x| x.to_be_bytes()).collect();
    b.extend(floats.iter().flat_map(|x| x.to_be_bytes()));
    b
}

/// `convert --to petsc` then `--from petsc` gives back the same model (CSR arrays, rewards,
/// discount) bit for bit, in both integer widths and with costs; the values of a solution go
/// to a PETSc Vec that `certify` reads and accepts at the bound the JSON values get (the same
/// numbers, so the same certificate).
#[test]
fn convert_round_trips_models_and_values_through_petsc_files() {
    let dir = scratch("convert-petsc");
    let w = World::env(
        &dir,
        &[
            "garnet",
            "--states",
            "30",
            "--actions",
            "3",
            "--branching",
            "4",
            "--seed",
            "5",
        ],
    )
    .solved(&["--tolerance", "1e-10"]);
    let d = dir.join("petsc");
    let d = d.to_str().unwrap();
    for extra in [&[][..], &["--petsc-indices", "64", "--costs"][..]] {
        let mut args = vec!["convert", &w.mdp, "--to", "petsc", "--out", d];
        args.extend(extra);
        run_ok(&args);
        let back = dir.join("back.json");
        let mut args = vec![
            "convert",
            d,
            "--from",
            "petsc",
            "--discount",
            "0.95",
            "--out",
            back.to_str().unwrap(),
        ];
        args.extend(extra.iter().filter(|a| **a == "--costs"));
        run_ok(&args);
        let (a, b) = (io::read_mdp(&w.mdp).unwrap(), io::read_mdp(&back).unwrap());
        assert_eq!(a.mdp.csr(), b.mdp.csr());
        let bits = |f: &MdpFile| {
            f.mdp
                .rewards()
                .iter()
                .map(|r| r.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(b.mdp.discount(), 0.95);
    }
    // The Vec (32-bit integers): the class id 1211214 = 0x127b4e, the length 30, the values.
    let v = dir.join("v.bin");
    run_ok(&[
        "convert",
        "--values",
        &w.sol,
        "--to",
        "petsc",
        "--out",
        v.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&v).unwrap();
    assert_eq!(&bytes[..8], &[0, 0x12, 0x7b, 0x4e, 0, 0, 0, 30]);
    assert_eq!(bytes.len(), 8 + 30 * 8);
    let a = run_json(&["certify", &w.mdp, "--values", &w.sol]);
    let b = run_json(&[
        "certify",
        &w.mdp,
        "--values",
        v.to_str().unwrap(),
        "--tolerance",
        "1e-8",
    ]);
    assert_eq!(a["bound"], b["bound"]);
}

/// A model written by hand in madupite's layout: S = 2, A = 2, P rows s·A + a =
/// [[1, 0], [0, 1], [0, 1], [0, 1]] (action 1 of state 0 moves to the absorbing state 1), stage
/// rewards g = [[0, 0], [1, 1]] as a sparse S × A Mat holding only its nonzeros (what
/// madupite's writePETScBinary writes). γ = 0.9: V*(1) = 1/(1 − 0.9) = 10, V*(0) = 0.9·10 = 9
/// (TWO_STATE's closed form). With `--costs` the same g is a cost: rewards −1 in state 1.
#[test]
fn convert_reads_a_hand_written_madupite_model() {
    let dir = scratch("convert-madupite");
    let p = write(
        &dir,
        "P.bin",
        petsc_bytes(
            &[1_211_216, 4, 2, 4, 1, 1, 1, 1, 0, 1, 1, 1],
            &[1.0, 1.0, 1.0, 1.0],
        ),
    );
    let g = write(
        &dir,
        "g.bin",
        petsc_bytes(&[1_211_216, 2, 2, 2, 0, 2, 0, 1], &[1.0, 1.0]),
    );
    let (p, g) = (p.to_str().unwrap(), g.to_str().unwrap());
    let out = dir.join("m.json");
    let o = out.to_str().unwrap();
    run_ok(&[
        "convert",
        "--from",
        "petsc",
        "--transitions",
        p,
        "--rewards",
        g,
        "--discount",
        "0.9",
        "--out",
        o,
    ]);
    let m = io::read_mdp(&out).unwrap().mdp;
    assert_eq!(m.rewards(), [0.0, 0.0, 1.0, 1.0]);
    let sol = run_json(&["solve", o, "--method", "pi", "--out", "-"]);
    let v = floats(&sol["values"]);
    assert!(
        (v[0] - 9.0).abs() < 1e-12 && (v[1] - 10.0).abs() < 1e-12,
        "{v:?}"
    );
    run_ok(&[
        "convert",
        "--from",
        "petsc",
        "--transitions",
        p,
        "--rewards",
        g,
        "--discount",
        "0.9",
        "--costs",
        "--out",
        o,
    ]);
    assert_eq!(
        io::read_mdp(&out).unwrap().mdp.rewards(),
        [0.0, 0.0, -1.0, -1.0]
    );
}

/// Malformed PETSc files and misuse: exit 1 with one line naming the file and the problem.
#[test]
fn convert_refuses_bad_petsc_files_in_one_line() {
    let dir = scratch("convert-bad");
    let m = write(&dir, "two.json", TWO_STATE);
    let m = m.to_str().unwrap();
    let g = write(
        &dir,
        "g.bin",
        petsc_bytes(&[1_211_216, 2, 2, 2, 0, 2, 0, 1], &[1.0, 1.0]),
    );
    let g = g.to_str().unwrap();
    let from = |p: &Path, needles: &[&str]| {
        run_err(
            &[
                "convert",
                "--from",
                "petsc",
                "--transitions",
                p.to_str().unwrap(),
                "--rewards",
                g,
                "--discount",
                "0.9",
                "--out",
                "-",
            ],
            needles,
        );
    };
    let good = [1_211_216, 4, 2, 4, 1, 1, 1, 1, 0, 1, 1, 1];
    let vals = [1.0; 4];
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        (
            "vec.bin",
            petsc_bytes(&[1_211_214, 2], &[1.0, 2.0]),
            vec!["vec.bin", "holds a PETSc Vec"],
        ),
        (
            "short.bin",
            petsc_bytes(&good, &vals)[..60].to_vec(),
            vec!["short.bin", "truncated", "4 values"],
        ),
        (
            "nnz.bin",
            petsc_bytes(&[1_211_216, 4, 2, 5, 1, 1, 1, 1, 0, 1, 1, 1], &vals),
            vec!["nnz.bin", "sum to 4", "5 nonzeros"],
        ),
        (
            "col.bin",
            petsc_bytes(&[1_211_216, 4, 2, 4, 1, 1, 1, 1, 0, 1, 2, 1], &vals),
            vec!["col.bin", "column index 2", "row 2"],
        ),
        (
            "nan.bin",
            petsc_bytes(&good, &[1.0, f64::NAN, 1.0, 1.0]),
            vec!["nan.bin", "NaN", "row 1"],
        ),
        (
            "sum.bin",
            petsc_bytes(&good, &[1.0, 0.5, 1.0, 1.0]),
            vec!["row 1 (state 0, action 1)", "sum to 0.5"],
        ),
    ];
    for (name, bytes, needles) in cases {
        from(&write(&dir, name, bytes), &needles);
    }
    // A wrong-length values Vec for certify.
    let v = write(
        &dir,
        "v.bin",
        petsc_bytes(&[1_211_214, 3], &[1.0, 2.0, 3.0]),
    );
    run_err(
        &["certify", m, "--values", v.to_str().unwrap()],
        &["v.bin", "values", "2", "3"],
    );
    let v = write(
        &dir,
        "vnan.bin",
        petsc_bytes(&[1_211_214, 2], &[1.0, f64::INFINITY]),
    );
    run_err(
        &["certify", m, "--values", v.to_str().unwrap()],
        &["vnan.bin", "value 1 is inf"],
    );
    run_err(
        &[
            "convert",
            "--from",
            "petsc",
            "--transitions",
            g,
            "--rewards",
            g,
            "--out",
            "-",
        ],
        &["--discount"],
    );
    run_err(
        &["convert", m, "--discount", "0.9", "--out", "-"],
        &["--discount", "--from petsc"],
    );
    let per_state = write(
        &dir,
        "ps.json",
        r#"{"format": "apprentice.mdp/1", "states": 2, "actions_per_state": [1, 2],
            "discount": 0.9, "transitions": [[[0, 1]], [[1, 1]], [[0, 1]]],
            "rewards": [0, 0, 0]}"#,
    );
    let d = dir.join("out");
    run_err(
        &[
            "convert",
            per_state.to_str().unwrap(),
            "--to",
            "petsc",
            "--out",
            d.to_str().unwrap(),
        ],
        &["ps.json", "same number of actions"],
    );
    // What PETSc files cannot hold is a warning, an error under --strict (nothing written).
    let named = write(
        &dir,
        "named.json",
        TWO_STATE.replace(
            "\"state_rewards\"",
            "\"state_names\": [\"a\", \"b\"], \"state_rewards\"",
        ),
    );
    let o = run([
        "convert",
        named.to_str().unwrap(),
        "--to",
        "petsc",
        "--out",
        d.to_str().unwrap(),
    ]);
    assert_ok(&o);
    assert!(stderr(&o).contains("warning: PETSc files do not store the model's names"));
    let d2 = dir.join("strict");
    run_err(
        &[
            "--strict",
            "convert",
            named.to_str().unwrap(),
            "--to",
            "petsc",
            "--out",
            d2.to_str().unwrap(),
        ],
        &["names", "--strict"],
    );
    assert!(!d2.exists());
}

/// `imitate --class linear|mlp` (issue 12, item 3): on IL1 every expert state is labelled, so
/// behaviour cloning with the one-hot linear class acting greedily copies the expert wherever
/// the tabular majority classifier does — the same `J` (second method: the tabular run) and
/// `ε = 0`; DAgger with the linear and the MLP class and AggreVaTe with the linear class on
/// IL5 (aliased observations) keep the file's `mixture_cost` within the file's own `bound`
/// (Theorems 4.1 and AggreVaTe's hold for any learner sequence, `proofs/dagger.md`,
/// `proofs/aggrevate.md`); and the options are checked in one line each.
#[test]
fn imitate_over_function_classes() {
    let dir = scratch("imitate-class");
    let il1 = World::env(&dir, &["start-cliff", "--horizon", "10"]);
    let tab = run_json(&["imitate", "bc", "--mdp", &il1.mdp, "--out", "-"]);
    let lin = run_json(&[
        "imitate", "bc", "--mdp", &il1.mdp, "--class", "linear", "--greedy", "--out", "-",
    ]);
    let (t, l) = (&tab["imitation"], &lin["imitation"]);
    assert_eq!(l["epsilon"], 0.0);
    assert!((t["cost"].as_f64().unwrap() - l["cost"].as_f64().unwrap()).abs() <= 1e-12);
    assert_eq!(l["class"], "linear");
    assert_eq!(l["features"], "onehot");
    let il5 = World::env(&dir, &["aliased-cliff-edge"]);
    for extra in [
        &["--class", "linear"][..],
        &["--class", "mlp", "--hidden", "4"][..],
    ] {
        let mut args = vec![
            "imitate",
            "dagger",
            "--mdp",
            &il5.mdp,
            "--max-iterations",
            "4",
        ];
        args.extend(extra);
        args.extend(["--out", "-"]);
        let i = run_json(&args)["imitation"].clone();
        let (cost, bound) = (
            i["mixture_cost"].as_f64().unwrap(),
            i["bound"].as_f64().unwrap(),
        );
        assert!(cost <= bound + 1e-9, "{extra:?}: {cost} > {bound}");
    }
    let agg = run_json(&[
        "imitate",
        "aggrevate",
        "--mdp",
        &il5.mdp,
        "--class",
        "linear",
        "--max-iterations",
        "3",
        "--out",
        "-",
    ]);
    let i = &agg["imitation"];
    assert!(i["mixture_cost"].as_f64().unwrap() <= i["bound"].as_f64().unwrap() + 1e-9);
    // Bad options, one line each.
    let m = il5.mdp.as_str();
    run_err(
        &[
            "imitate", "bc", "--mdp", m, "--class", "mlp", "--hidden", "0",
        ],
        &["--hidden", "width 0"],
    );
    run_err(
        &["imitate", "bc", "--mdp", m, "--hidden", "8"],
        &["--hidden", "--class mlp"],
    );
    run_err(
        &["imitate", "bc", "--mdp", m, "--features", "onehot"],
        &["--features", "--class"],
    );
    run_err(
        &["imitate", "searn", "--mdp", m, "--class", "linear"],
        &["searn"],
    );
    run_err(
        &[
            "imitate",
            "dagger",
            "--mdp",
            m,
            "--class",
            "linear",
            "--learner",
            "hedge",
        ],
        &["--learner", "class fit"],
    );
    let wrong = write(&dir, "phi.json", "[[1, 0], [0, 1], [1, 1], [0, 0]]");
    run_err(
        &[
            "imitate",
            "bc",
            "--mdp",
            m,
            "--class",
            "linear",
            "--features",
            wrong.to_str().unwrap(),
        ],
        &["4 rows", "observations"],
    );
    let nan = write(&dir, "phi.npy", npy(&[2, 1], [f64::NAN, 1.0]));
    run_err(
        &[
            "imitate",
            "bc",
            "--mdp",
            m,
            "--class",
            "linear",
            "--features",
            nan.to_str().unwrap(),
        ],
        &["non-finite"],
    );
}

/// `env navigation-targets` writes the many-target task (docs/environments.md §5): 2 targets on
/// a 4 × 4 maze are 2·4·16 = 128 states with the 8 perceptual features, the first a constant 1
/// and the wall indicators 0 or 1 (the documented layout); the start puts no mass on a target's
/// own cell; a scene outside 1–4 is a one-line error naming `scene`; and the imitation commands
/// read its features with `--class linear --features model`.
#[test]
fn env_navigation_targets_writes_the_task_set() {
    let dir = scratch("nav-targets");
    let w = World::env(
        &dir,
        &["navigation-targets", "--size", "4", "--targets", "2"],
    );
    let m = read_json(&w.mdp);
    assert_eq!(m["states"], 128);
    let features = m["features"].as_array().unwrap();
    assert_eq!(features.len(), 128);
    for row in features {
        let row = floats(row);
        assert_eq!(row.len(), 8);
        assert_eq!(row[0], 1.0);
        assert!(row[1..5].iter().all(|&x| x == 0.0 || x == 1.0));
    }
    let initial = floats(&m["initial"]);
    assert!((initial.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(initial.iter().filter(|&&p| p == 0.0).count(), 2 * 4);
    run_err(
        &["env", "navigation-targets", "--scene", "9", "--out", "-"],
        &["scene"],
    );
    let i = run_json(&[
        "imitate",
        "bc",
        "--mdp",
        &w.mdp,
        "--class",
        "linear",
        "--features",
        "model",
        "--out",
        "-",
    ])["imitation"]
        .clone();
    assert_eq!(i["features"], "model");
    assert!(i["cost"].as_f64().unwrap() >= i["expert_cost"].as_f64().unwrap() - 1e-9);
}
