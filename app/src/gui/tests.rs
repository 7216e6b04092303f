//! kittest tests that drive the real app by its labels (no display needed).

use std::path::Path;
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui::{Key, Modifiers};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};

use super::app::TrihexApp;
use super::settings::{AmountSetting, ImageSource, Settings, TransitionSetting};
use crate::views::testing::wait_for_label;

/// Longest wait for the worker (debug builds sample slowly).
const TIMEOUT: Duration = Duration::from_secs(180);

/// The app in a harness, tall enough for the whole side panel (kittest clicks where the
/// accessibility tree puts a widget, which does not follow the panel's scrolling). kittest's automatic accessibility check (every input widget has a
/// name) runs when the first frames settle, which for this app depends on how fast the first
/// sampling arrives; the tests call [`Harness::check_accessibility`] at fixed points instead.
///
/// The app runs through [`TrihexApp::show`] rather than as an `eframe::App`: kittest's eframe
/// support would build eframe with the platform accessibility adapter (AT-SPI over D-Bus, some
/// sixty crates) for these tests alone. The worker's wake-ups reach the harness's context.
fn harness(settings: Settings) -> Harness<'static, TrihexApp> {
    harness_of_size(settings, [1296.0, 1116.0])
}

/// [`harness`] with a window of `size` points.
fn harness_of_size(settings: Settings, size: [f32; 2]) -> Harness<'static, TrihexApp> {
    let harness_ctx: Arc<OnceLock<egui::Context>> = Arc::default();
    let wake = harness_ctx.clone();
    let app = TrihexApp::with_wake(settings, false, move || {
        if let Some(ctx) = wake.get() {
            ctx.request_repaint();
        }
    });
    Harness::builder()
        .with_size(size)
        .with_accessibility_check(false)
        .with_context_setup(move |ctx| {
            harness_ctx.get_or_init(|| ctx.clone());
        })
        .build_ui_state(|ui, app: &mut TrihexApp| app.show(ui), app)
}

/// Small, fast settings: 3000 dots.
fn quick() -> Settings {
    Settings { amount: AmountSetting::Count(3000), ..Settings::default() }
}

/// Steps until `done` holds (sleeping between frames: the worker runs on its own thread).
fn wait_until(h: &mut Harness<'_, TrihexApp>, what: &str, done: impl Fn(&TrihexApp) -> bool) {
    let start = Instant::now();
    while !done(h.state()) {
        assert!(start.elapsed() < TIMEOUT, "timed out waiting for {what}; message: {:?}", h.state().message);
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    h.step();
}

/// When the app next wants a frame: set by its repaint requests (immediate or delayed).
type Due = std::sync::Arc<std::sync::Mutex<Option<Instant>>>;

/// Records the app's repaint requests from now on, as an event loop would see them.
fn frames_on_request(h: &Harness<'_, TrihexApp>) -> Due {
    let due: Due = Default::default();
    let mark = due.clone();
    h.ctx.set_request_repaint_callback(move |info| {
        let at = Instant::now() + info.delay;
        if let Ok(mut d) = mark.lock() {
            *d = Some(d.map_or(at, |t| t.min(at)));
        }
    });
    due
}

/// Sleeps until a frame is due, then runs it.
fn step_when_due(h: &mut Harness<'_, TrihexApp>, due: &Due) {
    loop {
        let ready = due.lock().map(|mut d| d.take_if(|t| *t <= Instant::now()).is_some()).unwrap_or(true);
        if ready {
            h.step();
            return;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// Waits for the first stipples and for the worker to be idle.
fn ready(h: &mut Harness<'_, TrihexApp>) {
    wait_until(h, "the first stipples", |a| a.point_count() > 0 && !a.is_busy());
}

/// Replaces the text of the field labelled `label` by `text`.
fn type_into(h: &mut Harness<'_, TrihexApp>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.step();
    h.key_combination_modifiers(Modifiers::COMMAND, &[Key::A]);
    h.step();
    h.get_by_label(label).type_text(text);
    h.step();
}

/// A 64×48 grey ramp PNG at `path`.
fn write_ramp(path: &Path) {
    let img = image::GrayImage::from_fn(64, 48, |x, _| image::Luma([(x * 4) as u8]));
    img.save(path).expect("test image written");
}

#[test]
fn opens_on_the_default_image_with_stipples() {
    let mut h = harness(quick());
    ready(&mut h);
    let n = h.state().point_count();
    assert!((2900..3100).contains(&n), "{n} dots for 3000 asked");
    assert_eq!(h.state().settings.source, ImageSource::Default);
    assert!(h.query_by_label_contains(" dots").is_some(), "the status bar counts the dots");
    h.check_accessibility();
}

#[test]
fn loads_an_image_from_a_typed_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ramp.png");
    write_ramp(&path);
    let mut h = harness(quick());
    ready(&mut h);
    type_into(&mut h, "Image path", &path.display().to_string());
    h.get_by_label("Load").click();
    wait_until(&mut h, "the ramp's stipples", |a| a.shown_source() == Some(ImageSource::File(path.clone())));
    assert!(h.query_by_label("64 × 48 px").is_some(), "the image's size is shown");
    assert!(h.state().point_count() > 2500);
}

#[test]
fn gamma_changes_the_stipples() {
    let mut h = harness(quick());
    ready(&mut h);
    let (n0, g0) = (h.state().point_count(), h.state().points_generation());
    h.get_by_role_and_label(Role::Slider, "Gamma").set_value_accesskit(4.0);
    h.step();
    assert_eq!(h.state().settings.mapping.gamma, 4.0, "the slider moved the mapping");
    wait_until(&mut h, "the new stipples", |a| a.points_generation() > g0 && !a.is_busy());
    let n1 = h.state().point_count();
    assert_ne!(n0, n1, "a new sampling of the steeper mapping gives another count");
    let label = format!("{} dots", super::status::grouped(n1));
    assert!(h.query_by_label(&label).is_some(), "the status bar shows {label}");
}

#[test]
fn tile_borders_toggle_draws_the_overlay() {
    let mut h = harness(quick());
    ready(&mut h);
    assert!(!h.state().settings.overlays.tiles);
    assert!(h.state().overlay_status().is_empty(), "no overlay built while hidden");
    h.get_by_label("Tile borders").click();
    h.step();
    assert!(h.state().settings.overlays.tiles);
    wait_until(&mut h, "the overlay's status", |a| !a.overlay_status().is_empty());
    h.get_by_label("Tile borders").click();
    h.step();
    assert!(!h.state().settings.overlays.tiles);
}

#[test]
fn the_bake_window_opens_from_the_menu_bar() {
    let mut h = harness(quick());
    ready(&mut h);
    assert!(h.query_by_label("Table file").is_none(), "closed at first");
    h.get_by_label("Bake table").click();
    h.run_steps(3);
    assert!(h.query_by_label("Table file").is_some() && h.query_by_label("Bake").is_some());
}

#[test]
fn the_bake_window_scrolls_to_use_this_table_in_the_smallest_window() {
    // The app's smallest window (gui::run's minimum inner size) is shorter than the bake
    // window once a bake has finished: its rows scroll, so "Use this table" can be brought on
    // screen and clicked. Control: before scrolling it is not wholly on screen (without the
    // scrolling, the window pushed to the screen's edges cuts it at 480).
    let height = 480.0;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.thl");
    let mut h = harness_of_size(quick(), [720.0, height]);
    ready(&mut h);
    let bake = &mut h.state_mut().bake;
    (bake.parents, bake.iterations, bake.path) = (300, 2, path.display().to_string());
    h.get_by_label("Bake table").click();
    h.run_steps(3);
    h.get_by_label("Bake").scroll_to_me();
    h.run_steps(3);
    h.get_by_label("Bake").click();
    wait_for_label(&mut h, "baked").expect("the bake finishes");
    let below = h.get_by_label("Use this table").rect();
    assert!(
        below.bottom() > height,
        "the control: at first the button is not wholly in the window ({below:?})"
    );
    h.get_by_label("Use this table").scroll_to_me();
    h.run_steps(3);
    let rect = h.get_by_label("Use this table").rect();
    assert!(rect.top() >= 0.0 && rect.bottom() <= height, "scrolled into the window: {rect:?}");
    h.get_by_label("Use this table").click();
    h.run_steps(2);
    assert_eq!(h.state().settings.table, path.display().to_string());
}

#[test]
fn the_level_limit_caps_the_dots_levels() {
    let mut h = harness(Settings { amount: AmountSetting::Count(20_000), ..quick() });
    ready(&mut h);
    let (n0, (_, deepest)) = (h.state().point_count(), h.state().shown_levels().unwrap());
    assert!(deepest >= 2, "levels to cap ({deepest})");
    h.get_by_label("Level limit").click();
    h.step();
    assert_eq!(h.state().settings.max_level, Some(super::settings::DEFAULT_LEVEL_LIMIT));
    // Lower limits, one level at a time: no dot goes below the limit, and once the limit is
    // above the level the darkest areas need, they saturate (fewer dots). One level less than
    // the dots reach need not saturate: the descent is conservative (a tile descends when its
    // density bound reaches λ samples, though its children's mean may fall short), and such
    // a tile, capped, emits the same count one level up.
    let mut saturated = None;
    for limit in (1..u32::from(deepest)).rev() {
        h.state_mut().settings.max_level = Some(limit);
        let g0 = h.state().points_generation();
        wait_until(&mut h, "the capped stipples", |a| a.points_generation() > g0 && !a.is_busy());
        let (_, capped) = h.state().shown_levels().unwrap();
        assert!(u32::from(capped) <= limit, "dots at level {capped} below the limit {limit}");
        if h.state().point_count() < n0 {
            saturated = Some(limit);
            break;
        }
    }
    assert!(saturated.is_some(), "no level limit below {deepest} gave fewer dots than {n0}");
    h.get_by_label("Level limit").click();
    h.step();
    assert_eq!(h.state().settings.max_level, None, "unchecked: no limit");
}

/// The Transition choice reaches the sampler: with `blue`, "the table's" (the default) puts the
/// dots where "paths" does, since the table's metadata names it, and "blend", "per parent" and
/// "upper column" elsewhere (the control: most of the cat's dots sit between two columns).
#[test]
fn the_transition_choice_moves_the_dots_between_columns() {
    let mut h = harness(quick());
    ready(&mut h);
    assert_eq!(h.state().settings.transition, TransitionSetting::Table);
    let _ = h.get_by_label("Transition");
    let baked = h.state().shown_points();
    for (choice, same) in [
        (TransitionSetting::Blend, false),
        (TransitionSetting::PerParent, false),
        (TransitionSetting::Upper, false),
        (TransitionSetting::Paths, true),
    ] {
        let g0 = h.state().points_generation();
        h.state_mut().settings.transition = choice;
        wait_until(&mut h, "the resampled dots", |a| a.points_generation() > g0 && !a.is_busy());
        let points = h.state().shown_points();
        // It moves dots, it does not emit them (a few cross the image's edge).
        let ratio = points.len() as f64 / baked.len() as f64;
        assert!((ratio - 1.0).abs() < 0.01, "{choice:?}: {} dots against {}", points.len(), baked.len());
        assert_eq!(points == baked, same, "{choice:?}");
    }
}

#[test]
fn spectrum_panel_shows_p_low() {
    // A flat grey image: uniform density, where P_low measures the samples' blue-noise quality
    // (on a photograph the image's own structure is low-frequency power).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flat.png");
    image::GrayImage::from_pixel(120, 90, image::Luma([128])).save(&path).unwrap();
    let mut h = harness(Settings { source: ImageSource::File(path), ..quick() });
    ready(&mut h);
    assert!(h.query_by_label_contains("P_low").is_none(), "no spectrum while the panel is closed");
    h.get_by_label("Spectrum").click();
    let start = Instant::now();
    let label = loop {
        h.step();
        if let Some(node) = h.query_by_label_contains("P_low =") {
            break format!("{:?} {:?}", node.accesskit_node().label(), node.accesskit_node().value());
        }
        assert!(start.elapsed() < TIMEOUT, "no P_low label");
        std::thread::sleep(Duration::from_millis(10));
    };
    let value: f64 = label
        .split("P_low = ")
        .nth(1)
        .and_then(|v| v.split(|c: char| !(c.is_ascii_digit() || c == '.')).next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number in {label}"));
    h.check_accessibility();
    // Blue-noise stipples: far below white noise's 1 (METRICS.md §3).
    assert!(value.is_finite() && value > 0.0 && value < 0.3, "{label}");
}

/// Opens the Spectrum panel and expands its Quality sweep section.
fn open_quality_sweep(h: &mut Harness<'_, TrihexApp>) {
    h.get_by_label("Spectrum").click();
    h.run_steps(3);
    h.get_by_label("Quality sweep").scroll_to_me();
    h.run_steps(2);
    h.get_by_label("Quality sweep").click();
    h.run_steps(3);
    h.get_by_label("Run sweep").scroll_to_me();
    h.run_steps(2);
}

/// Sets the Quality sweep's spin box labelled `label` to `value`.
fn set_sweep_field(h: &mut Harness<'_, TrihexApp>, label: &str, value: f64) {
    h.get_by_role_and_label(Role::SpinButton, label).set_value_accesskit(value);
    h.step();
}

/// The text of the first label containing `needle`, if any.
fn label_text(h: &Harness<'_, TrihexApp>, needle: &str) -> Option<String> {
    h.query_by_label_contains(needle).map(|n| {
        let n = n.accesskit_node();
        n.value().or_else(|| n.label()).unwrap_or_default()
    })
}

/// How long a sweep test waits for its job, in frames 20 ms apart: a deadline, not a frame
/// count, so a loaded machine (a build beside the tests, a busy CI host: a count of the sweep
/// then takes many times longer in a debug build) only makes it slower, not failing.
const SWEEP_WAIT: Duration = Duration::from_secs(900);

/// Whether the wait that started at `start` may go on.
fn waiting(start: std::time::Instant) -> bool {
    start.elapsed() < SWEEP_WAIT
}

#[test]
fn the_quality_sweep_measures_the_table_against_none() {
    let mut h = harness(quick());
    ready(&mut h);
    open_quality_sweep(&mut h);
    h.check_accessibility();
    // Control: no verdict before a sweep has run.
    assert!(label_text(&h, "counts miss a").is_none(), "no summary before running");
    for (label, value) in [("From N", 1000.0), ("To N", 2000.0), ("Steps", 2.0), ("Seeds", 1.0)] {
        set_sweep_field(&mut h, label, value);
    }
    h.get_by_label("Run sweep").click();
    let mut summary = None;
    let start = std::time::Instant::now();
    while waiting(start) {
        h.step();
        summary = label_text(&h, "counts miss a");
        if summary.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let summary = summary.expect("the sweep finishes");
    assert!(
        summary.starts_with("blue: ") && summary.contains(" of 2 counts miss a blue-noise target"),
        "{summary}"
    );
    assert!(summary.contains("; worse than none at "), "{summary}");
    let header = label_text(&h, "against none at").expect("the header");
    assert!(header.contains("2 counts, N = 1000 … 2000, 1 seed(s)"), "{header}");
    assert!(label_text(&h, "stale").is_none(), "the table has not changed");
    // Another table marks the shown sweep stale rather than measuring again.
    h.state_mut().settings.table = "none".into();
    h.run_steps(3);
    let stale = label_text(&h, "stale").expect("a stale note");
    assert!(stale.contains("the table is now none (this sweep measured blue)"), "{stale}");
    assert_eq!(label_text(&h, "counts miss a").as_deref(), Some(summary.as_str()), "the sweep stays shown");
}

#[test]
fn the_quality_sweep_can_be_cancelled() {
    let mut h = harness(quick());
    ready(&mut h);
    open_quality_sweep(&mut h);
    // The default sweep, 16 counts up to 10⁵: far longer than the cancel takes.
    h.get_by_label("Run sweep").click();
    h.run_steps(2);
    assert!(label_text(&h, "of 16 counts").is_some(), "the progress bar counts the plan");
    // Cancelled once a count is done: the cancel is seen between counts, not only before the
    // first.
    let start = std::time::Instant::now();
    while waiting(start) {
        h.step();
        if label_text(&h, "of 16 counts").is_some_and(|t| !t.starts_with("0 of")) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    h.get_by_label("Cancel sweep").click();
    let mut note = None;
    let start = std::time::Instant::now();
    while waiting(start) {
        h.step();
        note = label_text(&h, "sweep cancelled");
        if note.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let note = note.expect("the sweep stops");
    let done: usize = note
        .strip_prefix("sweep cancelled after ")
        .and_then(|r| r.split_whitespace().next())
        .and_then(|d| d.parse().ok())
        .unwrap_or_else(|| panic!("no count in {note}"));
    assert!(note.ends_with(" of 16 counts") && (1..16).contains(&done), "{note}");
    assert!(label_text(&h, "counts miss a").is_none(), "no summary of a cancelled sweep");
    assert!(h.query_by_label("Cancel sweep").is_none() && h.query_by_label("Run sweep").is_some());
}

#[test]
fn exports_an_svg_page() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.svg");
    let mut h = harness(quick());
    ready(&mut h);
    h.get_by_label("Export… Ctrl+E").click();
    h.run_steps(3);
    h.check_accessibility();
    type_into(&mut h, "Export path", &path.display().to_string());
    assert_eq!(h.state().settings.export.path, path.display().to_string());
    h.get_by_label("Write file").click();
    wait_until(&mut h, "the export", |a| a.message.as_ref().is_some_and(|m| m.text.starts_with("wrote")));
    let svg = std::fs::read_to_string(&path).expect("the SVG exists");
    assert!(
        svg.contains("<svg") && svg.contains("1 stipples") && svg.contains("mm\""),
        "{}",
        &svg[..300.min(svg.len())]
    );
    let circles = svg.matches("<circle").count();
    assert_eq!(circles, h.state().point_count(), "one circle per dot");
    assert!(!svg.contains("inkscape:label=\"%"), "no tile-border layer unless asked");
    // No temporary file is left beside it.
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // Again with the tile borders of level 2, in a layer plotter tools skip.
    let bordered = dir.path().join("borders.svg");
    h.get_by_label("in a % layer").click();
    h.step();
    assert!(h.state().settings.export.tile_borders);
    type_into(&mut h, "Export path", &bordered.display().to_string());
    h.get_by_label("Write file").click();
    wait_until(&mut h, "the bordered export", |a| {
        a.message.as_ref().is_some_and(|m| m.text.starts_with("wrote") && m.text.contains("tile borders"))
    });
    let svg = std::fs::read_to_string(&bordered).expect("the bordered SVG exists");
    let layer = svg.find("inkscape:label=\"% tile borders (level 2)\"").expect("the % layer");
    assert!(layer > svg.find("1 stipples").unwrap(), "borders above the stipples");
    assert!(svg[layer..].matches("<path").count() >= 10, "level-2 outlines over the image");
    assert_eq!(svg.matches("<circle").count(), circles, "the same dots");
}

#[test]
fn a_bad_image_shows_an_error_and_keeps_the_stipples() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.png");
    std::fs::write(&path, b"this is not a PNG").unwrap();
    let mut h = harness(quick());
    ready(&mut h);
    let (n, g) = (h.state().point_count(), h.state().points_generation());
    type_into(&mut h, "Image path", &path.display().to_string());
    h.get_by_label("Load").click();
    wait_until(&mut h, "the error", |a| a.message.as_ref().is_some_and(|m| m.error));
    let text = h.state().message.clone().unwrap().text;
    assert!(text.contains("broken.png"), "{text}");
    assert!(h.query_by_label_contains("broken.png").is_some(), "the message is in the window");
    assert_eq!((h.state().point_count(), h.state().points_generation()), (n, g), "the previous work stays");
    assert_eq!(h.state().settings.source, ImageSource::Default);
}

#[test]
fn a_missing_table_is_reported_and_the_stipples_stay() {
    let mut h = harness(Settings { table: "no/such/table.thl".into(), ..quick() });
    wait_until(&mut h, "the error", |a| a.message.as_ref().is_some_and(|m| m.error));
    assert!(h.state().message.as_ref().unwrap().text.contains("no such table file"));
    // Nothing was on screen: the app falls back to tile centroids and shows them.
    wait_until(&mut h, "the centroid stipples", |a| a.point_count() > 0);
    assert_eq!(h.state().settings.table, "none");
    assert!(h.state().message.as_ref().is_some_and(|m| m.error), "the message stays until dismissed");
}

/// The interactive targets with 10⁵ dots (run in release: `cargo test --release -p trihex-app
/// timing -- --ignored --nocapture`): slider → new stipples latency, and the CPU time of pan
/// frames (layout, dot mesh, tessellation; no GPU).
/// Slider-to-stipples latency and pan frames, CPU time (kittest has no GPU): after the input
/// frame, frames run only when the app asks for one, as in eframe's event loop, so idle
/// frames do not take cores from the worker. The latency ends with the frame that draws the
/// new points; a screen adds its presentation (at most one refresh) on top.
#[test]
#[ignore = "timing; run in release"]
fn timing_with_1e5_and_1e6_dots() {
    for (count, table) in [(100_000, "blue"), (100_000, "none"), (1_000_000, "blue")] {
        let mut h = harness(Settings {
            amount: AmountSetting::Count(count),
            table: table.into(),
            ..Settings::default()
        });
        ready(&mut h);
        let due = frames_on_request(&h);
        let mut latencies = Vec::new();
        let mut redraws = Vec::new();
        let mut samplings = Vec::new();
        let mut frame_counts = Vec::new();
        for gamma in [2.0, 2.2, 2.4, 2.6, 2.8] {
            let g0 = h.state().points_generation();
            let start = Instant::now();
            h.get_by_role_and_label(Role::Slider, "Gamma").set_value_accesskit(gamma);
            // The frame of the input event, then frames only when the app asks for one (the
            // worker's wake-up, a progress tick), as eframe's event loop runs them.
            h.step();
            let mut frames = 1;
            while h.state().points_generation() == g0 {
                assert!(start.elapsed() < TIMEOUT, "timed out waiting for the resampling");
                step_when_due(&mut h, &due);
                frames += 1;
            }
            latencies.push(start.elapsed().as_secs_f64() * 1e3);
            frame_counts.push(frames);
            samplings.push(h.state().sample_time().as_secs_f64() * 1e3);
            // The frame that drew the new points: the quads, or the picture from 10⁶ dots.
            let drawing = if count >= super::canvas::RASTER_FROM {
                h.state().picture_time()
            } else {
                h.state().mesh_time()
            };
            redraws.push(drawing.as_secs_f64() * 1e3);
        }
        let before = h.state().view_centre();
        let centre = egui::pos2(800.0, 400.0);
        h.drag_at(centre);
        let mut frames = Vec::new();
        for i in 0..60 {
            h.hover_at(centre + egui::vec2(i as f32 * 3.0, i as f32));
            let start = Instant::now();
            h.step();
            frames.push(start.elapsed().as_secs_f64() * 1e3);
        }
        let moved = h.state().view_centre().zip(before).map(|(a, b)| (a - b).length());
        assert!(moved.is_some_and(|d| d > 0.0), "the drag panned the view ({moved:?})");
        frames.sort_by(f64::total_cmp);
        latencies.sort_by(f64::total_cmp);
        redraws.sort_by(f64::total_cmp);
        samplings.sort_by(f64::total_cmp);
        println!(
            "{count} dots, table {table}: slider → stipples median {:.1} ms (max {:.1}; sampling {:.1} ms of it; frames {frame_counts:?}), drawing them {:.1} ms; pan frame median {:.2} ms, p95 {:.2} ms, mesh {:.2} ms",
            latencies[2],
            latencies[4],
            samplings[2],
            redraws[2],
            frames[30],
            frames[57],
            h.state().mesh_time().as_secs_f64() * 1e3
        );
    }
}
