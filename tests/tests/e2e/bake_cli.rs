//! `trihex bake` and `--lut FILE` on `sample` and `stipple`: a baked table is read back and
//! moves the samples, bakes are reproducible to the byte, damaged tables and bad targets are
//! refused, and no refused or cancelled bake leaves a file. Bakes use tiny parameters
//! ([`TINY`]: well under a second on the default λ = 37 tiling), not a useful table.

use std::path::Path;
use std::process::Output;

use trihex_tests::{assert_refused, read_xy, stderr, stdout, trihex};

/// Bake flags small enough for a test: the shape key, 300 parents, 3 iterations a column.
const TINY: [&str; 7] = ["--quick", "--parents", "300", "--iterations", "3", "--key", "shape"];

/// Runs `trihex bake --target TARGET -o OUT` with [`TINY`] and `extra` arguments.
fn bake(target: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["bake", "--target", target, "-o", out.to_str().unwrap()];
    args.extend_from_slice(&TINY);
    args.extend_from_slice(extra);
    trihex(&args)
}

/// Runs `trihex sample --lut LUT -n 2000 --density-fn constant -o OUT` (the adaptive path, so
/// that `none` and a table differ in the offsets only).
fn sample(lut: &str, out: &Path) -> Output {
    trihex(&["sample", "--lut", lut, "-n", "2000", "--density-fn", "constant", "-o", out.to_str().unwrap()])
}

/// Asserts success, returning stdout.
fn ok(o: &Output, what: &str) -> String {
    assert!(o.status.success(), "{what}: {}", stderr(o));
    stdout(o)
}

#[test]
fn a_baked_table_is_read_by_sample_and_stipple_and_moves_the_samples() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("gbn.thl");
    let summary = ok(&bake("gbn", &table, &["--json"]), "bake");
    let json: serde_json::Value = serde_json::from_str(summary.trim()).expect("one JSON object");
    let bytes = std::fs::metadata(&table).unwrap().len();
    assert_eq!(json["bytes"].as_u64(), Some(bytes), "{json}");
    assert_eq!(json["file"].as_str(), Some(table.to_str().unwrap()), "{json}");
    assert_eq!(json["key"], "shape", "{json}");
    assert_eq!(json["target"], "gbn", "{json}");
    assert_eq!(json["seed"].as_u64(), Some(1), "{json}");
    assert!(json["rows"].as_u64().is_some_and(|r| r > 0) && json["seconds"].is_number(), "{json}");
    assert!(std::fs::read(&table).unwrap().starts_with(b"TRIHEXLT"), "table magic");

    let (with, without) = (dir.path().join("lut.csv"), dir.path().join("none.csv"));
    ok(&sample(table.to_str().unwrap(), &with), "sample --lut FILE");
    ok(&sample("none", &without), "sample --lut none");
    let (a, b) = (read_xy(&with), read_xy(&without));
    assert!((0.9..1.1).contains(&(a.len() as f64 / 2000.0)), "{} samples for 2000", a.len());
    assert_ne!(a, b, "the table does not move the samples");
    assert!(a.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..1.0).contains(y)), "outside [0,1)²");
    // A uniform request (no density) also takes the table.
    let uniform = dir.path().join("uniform.csv");
    ok(
        &trihex(&["sample", "--lut", table.to_str().unwrap(), "-n", "2000", "-o", uniform.to_str().unwrap()]),
        "uniform",
    );
    assert_eq!(read_xy(&uniform), a, "a uniform request is the constant density's sampling");

    let svg = dir.path().join("page.svg");
    ok(
        &trihex(&[
            "stipple",
            "default",
            "-n",
            "2000",
            "--lut",
            table.to_str().unwrap(),
            "-o",
            svg.to_str().unwrap(),
        ]),
        "stipple --lut FILE",
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("gbn.thl"), "the SVG metadata names the table");

    // A table is tied to its tiling.
    let o = trihex(&[
        "sample",
        "--lut",
        table.to_str().unwrap(),
        "--lambda",
        "7",
        "-n",
        "500",
        "-o",
        with.to_str().unwrap(),
    ]);
    assert_refused(&o, "table of another tiling");
    assert!(stderr(&o).contains("another tiling"), "{}", stderr(&o));
}

#[test]
fn the_same_bake_twice_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b, c) = (dir.path().join("a.thl"), dir.path().join("b.thl"), dir.path().join("c.thl"));
    let o = bake("step:0.4", &a, &[]);
    let line = ok(&o, "bake a");
    assert!(line.contains("a.thl") && line.contains("bytes") && line.contains("rows"), "summary: {line}");
    // stderr is a pipe here, not a terminal: progress comes as lines, one per 5 % of the work.
    let progress: Vec<String> =
        stderr(&o).lines().filter(|l| l.contains("of the work")).map(String::from).collect();
    assert_eq!(progress.len(), 20, "{progress:?}");
    assert!(
        progress.last().unwrap().contains("100% of the work") && progress[0].contains("ETA"),
        "{progress:?}"
    );
    ok(&bake("step:0.4", &b, &[]), "bake b");
    ok(&bake("step:0.4", &c, &["--seed", "2"]), "bake c");
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(bytes, std::fs::read(&b).unwrap(), "same bake, different bytes");
    assert_ne!(bytes, std::fs::read(&c).unwrap(), "the seed changes nothing");
}

/// `--gbn-sigma` sets the GBN kernel width of the bake: 0.7 is the default's (the same bytes),
/// 0.6 and the knots 1:0.6,36:0.7 (0.6 at column 1 rising to 0.7) other tables, each recorded
/// in the file's optimizer line.
#[test]
fn the_gbn_kernel_width_is_the_bakes_and_recorded() {
    use trihex::lut::read_lut;
    let lib = trihex::tiling::library(trihex::tiling::LibraryKey::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    ok(&bake("gbn", &path("default.thl"), &[]), "default");
    ok(&bake("gbn", &path("s07.thl"), &["--gbn-sigma", "0.7"]), "0.7");
    ok(&bake("gbn", &path("s06.thl"), &["--gbn-sigma", "0.6"]), "0.6");
    ok(&bake("gbn", &path("knots.thl"), &["--gbn-sigma", "1:0.6,36:0.7"]), "knots");
    let bytes = |name: &str| std::fs::read(path(name)).unwrap();
    assert_eq!(bytes("default.thl"), bytes("s07.thl"), "--gbn-sigma 0.7 is not the default");
    assert_ne!(bytes("default.thl"), bytes("s06.thl"), "--gbn-sigma 0.6 changed nothing");
    for other in ["default.thl", "s06.thl"] {
        assert_ne!(bytes("knots.thl"), bytes(other), "the knots bake is the same as {other}");
    }
    let optimizer = |name: &str| read_lut(&path(name), lib).unwrap().meta().optimizer.clone();
    assert!(optimizer("s06.thl").contains("sigma_factor=0.6"), "{}", optimizer("s06.thl"));
    assert!(optimizer("default.thl").contains("sigma_factor=0.7"), "{}", optimizer("default.thl"));
    assert!(optimizer("knots.thl").contains("sigma_factor=1:0.6,36:0.7 "), "{}", optimizer("knots.thl"));
}

/// `bake --transition` is recorded in the table's metadata, and a `--from` re-bake without the
/// flag keeps its base's: over a per-parent table the re-baked file says per-parent (so
/// `sample` keeps taking it), unless `--transition blend` is given (the control); a bake
/// without `--from` or flag is blended.
#[test]
fn a_rebake_keeps_its_bases_transition_unless_told() {
    use trihex::lut::read_lut;
    use trihex::sampling::Transition;
    let lib = trihex::tiling::library(trihex::tiling::LibraryKey::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let from = path("pp.thl");
    let from = from.to_str().unwrap();
    ok(&bake("gbn", &path("pp.thl"), &["--transition", "per-parent"]), "per-parent bake");
    ok(&bake("gbn", &path("plain.thl"), &[]), "plain bake");
    ok(&bake("gbn", &path("kept.thl"), &["--from", from, "--columns", "3"]), "re-bake");
    ok(&bake("gbn", &path("told.thl"), &["--from", from, "--columns", "3", "--transition", "blend"]), "told");
    let transition = |name: &str| read_lut(&path(name), lib).unwrap().meta().transition();
    assert_eq!(transition("pp.thl"), Transition::PerParent);
    assert_eq!(transition("plain.thl"), Transition::Blend);
    assert_eq!(transition("kept.thl"), Transition::PerParent, "the base's transition");
    assert_eq!(transition("told.thl"), Transition::Blend, "the flag wins");
}

/// `--from T --columns L` re-bakes the listed columns of T and keeps the others: over a
/// table of seed 2, re-baking columns 1, 5–6 and 30 with seed 1 gives seed 1's whole bake
/// there and seed 2's table elsewhere (control: the two whole bakes differ in every column).
#[test]
fn a_rebake_of_some_columns_keeps_the_others() {
    use trihex::lut::read_lut;
    let lib = trihex::tiling::library(trihex::tiling::LibraryKey::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (one, two, mixed) = (dir.path().join("1.thl"), dir.path().join("2.thl"), dir.path().join("m.thl"));
    ok(&bake("gbn", &one, &[]), "bake seed 1");
    ok(&bake("gbn", &two, &["--seed", "2"]), "bake seed 2");
    let summary = ok(
        &bake("gbn", &mixed, &["--from", two.to_str().unwrap(), "--columns", "1,5-6,30", "--json"]),
        "rebake",
    );
    let json: serde_json::Value = serde_json::from_str(summary.trim()).expect("one JSON object");
    assert_eq!(json["key"], "shape", "the base's key: {json}");
    let [a, b, m] = [&one, &two, &mixed].map(|p| read_lut(p, lib).unwrap());
    assert!(m.meta().params.contains("rebaked columns=1,5-6,30 over crc="), "{}", m.meta().params);
    let per_row = trihex::lut::table::entries_per_row(37);
    let (a, b, m) = (a.offsets(), b.offsets(), m.offsets());
    for c in 1..37 {
        let column = |t: &[trihex::DVec2]| -> Vec<trihex::DVec2> {
            (0..t.len() / per_row)
                .flat_map(|row| (0..c).map(move |i| t[row * per_row + trihex::lut::table::entry(c, i)]))
                .collect()
        };
        assert_ne!(column(&a), column(&b), "column {c}: the seeds give the same table");
        let expected = if [1, 5, 6, 30].contains(&c) { column(&a) } else { column(&b) };
        assert!(column(&m) == expected, "column {c}");
    }
    for (flags, what, needle) in [
        (vec!["--from", two.to_str().unwrap()], "--from without --columns", "--columns"),
        (vec!["--columns", "3"], "--columns without --from", "--from"),
        (vec!["--from", two.to_str().unwrap(), "--columns", "2,2"], "a column twice", "twice"),
        (vec!["--from", two.to_str().unwrap(), "--columns", "9-3"], "an empty range", "empty"),
        (vec!["--from", two.to_str().unwrap(), "--columns", "37"], "column λ", "1 … 36"),
    ] {
        let out = dir.path().join("refused.thl");
        let o = bake("gbn", &out, &flags);
        assert_refused(&o, what);
        assert!(stderr(&o).contains(needle), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: an output file was created");
    }
    let out = dir.path().join("x.thl");
    let o = trihex(
        &["bake", "--target", "gbn", "-o", out.to_str().unwrap(), "--key", "position"]
            .into_iter()
            .chain(["--from", two.to_str().unwrap(), "--columns", "3"])
            .collect::<Vec<_>>(),
    );
    assert_refused(&o, "another key");
    assert!(stderr(&o).contains("the table has key shape"), "{}", stderr(&o));
    // A table of another target.
    let o = bake("step:0.4", &dir.path().join("x.thl"), &["--from", two.to_str().unwrap(), "--columns", "3"]);
    assert_refused(&o, "another target");
    assert!(stderr(&o).contains("baked for target gbn"), "{}", stderr(&o));
}

#[test]
fn damaged_tables_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("t.thl");
    ok(&bake("gbn", &table, &[]), "bake");
    let bytes = std::fs::read(&table).unwrap();
    let out = dir.path().join("x.csv");

    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    let damaged = dir.path().join("flipped.thl");
    std::fs::write(&damaged, &flipped).unwrap();
    let o = sample(damaged.to_str().unwrap(), &out);
    assert_refused(&o, "flipped byte");
    let err = stderr(&o);
    assert!(err.contains("flipped.thl") && (err.contains("checksum") || err.contains("damaged")), "{err}");

    let truncated = dir.path().join("truncated.thl");
    std::fs::write(&truncated, &bytes[..bytes.len() - 100]).unwrap();
    let o = sample(truncated.to_str().unwrap(), &out);
    assert_refused(&o, "truncated");
    let err = stderr(&o);
    assert!(err.contains("truncated.thl") && err.contains("truncated"), "{err}");

    let missing = dir.path().join("missing.thl");
    let o = sample(missing.to_str().unwrap(), &out);
    assert_refused(&o, "missing");
    assert!(stderr(&o).contains("missing.thl"), "{}", stderr(&o));
    let o = sample("purple", &out);
    assert_refused(&o, "a name that is neither shipped nor a file");
    assert!(stderr(&o).contains("--lut purple"), "{}", stderr(&o));
    assert!(!out.exists(), "a refused run wrote its output");
}

#[test]
fn bad_targets_and_outputs_are_refused_before_baking() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.thl");
    for (target, what, needle) in [
        ("nope", "unknown target", "nope"),
        ("step:abc", "malformed step", "step:abc"),
        ("peak:0.5", "peak without height and width", "peak:0.5"),
        ("curve:no-such.csv", "missing curve file", "no-such.csv"),
    ] {
        let o = bake(target, &out, &[]);
        assert_refused(&o, what);
        assert!(stderr(&o).contains(needle), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: an output file was created");
    }
    for (target, flags, what) in [
        ("gbn", ["--key", "grandparent"], "unknown key"),
        ("gbn", ["--parents", "0"], "no parents"),
        ("gbn", ["--gbn-sigma", "0.05"], "kernel too narrow"),
        ("gbn", ["--gbn-sigma", "NaN"], "kernel width NaN"),
        ("gbn", ["--gbn-sigma", "9:0.5,3:0.6"], "knot columns decreasing"),
        ("step:0.4", ["--gbn-sigma", "0.6"], "kernel width for a step target"),
        ("gbn", ["--lattice-target", "2"], "lattice target without the guard"),
        ("gbn", ["--lattice-class-parents", "1000"], "class window without the guard"),
        ("gbn", ["--lattice-step", "0.5"], "guard step without the guard"),
    ] {
        let o = trihex(&[&["bake", "--target", target, "-o", out.to_str().unwrap()][..], &flags].concat());
        assert_refused(&o, what);
        assert!(stderr(&o).contains(&flags.join(" ")), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: an output file was created");
    }
    for (flags, needle, what) in [
        (&["--lattice-relative"][..], "--lattice-relative", "relative target without the guard"),
        (&["--no-lattice-halfway"], "--no-lattice-halfway", "no halfway guard without the guard"),
        (&["--lattice-guard", "1", "--lattice-step", "0"], "--lattice-step 0", "guard step 0"),
        (&["--lattice-guard", "1", "--lattice-step", "1.5"], "--lattice-step 1.5", "guard step above 1"),
        (&["--lattice-guard", "1", "--lattice-step", "NaN"], "--lattice-step NaN", "guard step NaN"),
    ] {
        let o = trihex(&[&["bake", "--target", "gbn", "-o", out.to_str().unwrap()][..], flags].concat());
        assert_refused(&o, what);
        assert!(stderr(&o).contains(needle), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: an output file was created");
    }
    // A missing folder fails at once, not after the bake (a full bake takes minutes).
    let start = std::time::Instant::now();
    let o =
        trihex(&["bake", "--target", "gbn", "-o", dir.path().join("no/such/dir/x.thl").to_str().unwrap()]);
    assert_refused(&o, "missing folder");
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(start.elapsed().as_secs_f64() < 5.0, "the path was checked only after baking");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "files left behind");
}

/// Ctrl-C (SIGINT) during a full bake: exit code 2, a message saying so, and no file.
#[cfg(unix)]
#[test]
fn an_interrupted_bake_writes_nothing() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("full.thl");
    let child = Command::new(trihex_tests::trihex_bin())
        .args(["bake", "--target", "gbn", "-o", out.to_str().unwrap()])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trihex can be started");
    // Time for the handler to be installed (the shipped library loads in milliseconds).
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill");
    assert!(status.success(), "kill -INT failed");
    let start = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(start.elapsed() < Duration::from_secs(30), "the bake did not stop promptly");
    assert_refused(&o, "interrupted bake");
    assert!(stderr(&o).contains("cancelled"), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "an interrupted bake left a file");
}

/// `--from T --paths B:A` bakes before/after path sets over T's columns: the columns are
/// kept, the file is format version 4 and records `transition=paths`, `sample` reads it (its
/// default transition then differs from `--transition per-parent` at a fractional density),
/// the same bake twice gives the same bytes, and bad bounds are refused before baking.
#[test]
fn path_sets_are_baked_over_a_tables_columns_and_sampled() {
    use trihex::lut::read_lut;
    use trihex::sampling::Transition;
    let lib = trihex::tiling::library(trihex::tiling::LibraryKey::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    ok(&bake("gbn", &path("base.thl"), &[]), "base bake");
    let base = path("base.thl");
    let base = base.to_str().unwrap();
    let paths = ["--from", base, "--paths", "3:5", "--path-fractions", "3"];
    let summary = ok(&bake("gbn", &path("p.thl"), &[&paths[..], &["--json"]].concat()), "paths bake");
    assert!(summary.contains("\"bytes\""), "{summary}");
    ok(&bake("gbn", &path("q.thl"), &paths), "the same paths bake again");
    let bytes = std::fs::read(path("p.thl")).unwrap();
    assert_eq!(bytes[8..12], 4u32.to_le_bytes(), "format version 4");
    assert_eq!(bytes, std::fs::read(path("q.thl")).unwrap(), "reproducible");
    let (b, p) = (read_lut(&path("base.thl"), lib).unwrap(), read_lut(&path("p.thl"), lib).unwrap());
    assert_eq!(b.offsets(), p.offsets(), "the columns are kept");
    assert_eq!(p.meta().transition(), Transition::Paths);
    assert!(p.meta().params.contains("paths=3:5 path_fractions=3"), "{}", p.meta().params);
    let bounds = p.paths().map(|s| (s.before_to(), s.after_to()));
    assert_eq!(bounds, Some((3, 5)));
    // Sampled at ρ ≈ 2.5 per parent somewhere on the ramp: the table's own transition moves
    // points that per-parent passages leave at the columns.
    let table = path("p.thl");
    let run = |extra: &[&str], out: &str| {
        let out = path(out);
        let mut args = vec!["sample", "--lut", table.to_str().unwrap(), "-n", "6000", "--density-fn", "ramp"];
        args.extend_from_slice(&["-o", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        ok(&trihex(&args), "sample");
        read_xy(&out)
    };
    let (own, per_parent) = (run(&[], "own.csv"), run(&["--transition", "per-parent"], "pp.csv"));
    // The same children are emitted; a moved one may leave the square at its edge.
    assert!(own.len().abs_diff(per_parent.len()) < 30, "{} against {}", own.len(), per_parent.len());
    assert_ne!(own, per_parent, "the path sets move them");
    for (flags, what, needle) in [
        (vec!["--from", base, "--paths", "5:3"], "before past after", "--paths 5:3"),
        (vec!["--from", base, "--paths", "2:37"], "past column λ − 1", "--paths 2:37"),
        (vec!["--from", base, "--paths", "x"], "not B:A", "expected B:A"),
        (vec!["--from", base, "--paths", "0:0"], "no interval", "no interval"),
        (
            vec!["--from", base, "--paths", "2:4", "--path-fractions", "0"],
            "no fraction",
            "--path-fractions 0",
        ),
        (vec!["--paths", "2:4"], "--paths without --from", "--from"),
        (vec!["--from", base], "--from alone", "--columns"),
        (vec!["--from", base, "--paths", "2:4", "--columns", "3"], "--paths with --columns", "--columns"),
    ] {
        let out = path("refused.thl");
        let o = bake("gbn", &out, &flags);
        assert_refused(&o, what);
        assert!(stderr(&o).contains(needle), "{what}: {}", stderr(&o));
        assert!(!out.exists(), "{what}: an output file was created");
    }
}
