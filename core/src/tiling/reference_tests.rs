//! Cross-check with the 37 hextile shapes recovered from the authors' talk figure
//! (`shared/reference/hextile_classes_from_talk_figure.json`, chirality 3 + 4ω).
//!
//! What is checked: mirrored into our chirality by (q, r) → (q + r, −r) (= [`Cell::conj`]),
//! with hextile indices mapped by z = ω⁵·conj(z_J) (conj(3 + 4ω) = ω⁵·(4 + 3ω)), every JSON
//! shape is exactly the shape our construction gives its class under ONE admissible triplet
//! assignment, read off the shapes themselves: each (triple point owner class, sequence)
//! word is the set of that row's cells missing from one shape. The assignment is then
//! rebuilt with [`Hextiling::from_triplets`] and all 37 shapes, their added and removed
//! cells compared exactly. Its triplets all lie in
//! [`TripletCandidates::NonTrivialLastBitClear`] (the authors' apparent set) and it equals
//! [`talk_figure_triplets`], the committed literal.
//!
//! The JSON is read with a minimal parser of the subset it uses (objects, arrays, strings,
//! integers): serde_json is not a dependency of core.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::{Hextiling, ShuffleMode, Triplet, TripletCandidates, outgoing_rows, talk_figure_triplets};
use crate::lattice::{Cell, Subdivision};
use crate::tiling::EdgeWord;

/// A JSON value of the subset the reference file uses.
#[derive(Debug)]
enum Json {
    Object(Vec<(String, Json)>),
    Array(Vec<Json>),
    String(String),
    Integer(i64),
}

impl Json {
    fn get(&self, key: &str) -> &Json {
        match self {
            Json::Object(kv) => {
                &kv.iter().find(|(k, _)| k == key).unwrap_or_else(|| panic!("no key {key}")).1
            }
            _ => panic!("not an object"),
        }
    }

    fn cells(&self) -> Vec<Cell> {
        match self {
            Json::Array(items) => items
                .iter()
                .map(|p| match p {
                    Json::Array(qr) => match qr.as_slice() {
                        [Json::Integer(q), Json::Integer(r)] => Cell::new(*q, *r),
                        _ => panic!("not a cell"),
                    },
                    _ => panic!("not a cell"),
                })
                .collect(),
            _ => panic!("not an array"),
        }
    }
}

struct Parser<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn expect(&mut self, b: u8) {
        self.skip_ws();
        assert_eq!(self.bytes.get(self.pos), Some(&b), "expected {:?} at {}", b as char, self.pos);
        self.pos += 1;
    }

    fn peek(&mut self) -> u8 {
        self.skip_ws();
        self.bytes[self.pos]
    }

    fn string(&mut self) -> String {
        self.expect(b'"');
        let mut out = Vec::new();
        loop {
            let b = self.bytes[self.pos];
            self.pos += 1;
            match b {
                b'"' => break,
                b'\\' => {
                    let e = self.bytes[self.pos];
                    self.pos += 1;
                    out.push(match e {
                        b'n' => b'\n',
                        b't' => b'\t',
                        other => other,
                    });
                }
                _ => out.push(b),
            }
        }
        String::from_utf8(out).expect("utf-8")
    }

    fn value(&mut self) -> Json {
        match self.peek() {
            b'{' => {
                self.expect(b'{');
                let mut kv = Vec::new();
                if self.peek() == b'}' {
                    self.pos += 1;
                    return Json::Object(kv);
                }
                loop {
                    let k = self.string();
                    self.expect(b':');
                    kv.push((k, self.value()));
                    match self.peek() {
                        b',' => self.pos += 1,
                        _ => {
                            self.expect(b'}');
                            return Json::Object(kv);
                        }
                    }
                }
            }
            b'[' => {
                self.expect(b'[');
                let mut items = Vec::new();
                if self.peek() == b']' {
                    self.pos += 1;
                    return Json::Array(items);
                }
                loop {
                    items.push(self.value());
                    match self.peek() {
                        b',' => self.pos += 1,
                        _ => {
                            self.expect(b']');
                            return Json::Array(items);
                        }
                    }
                }
            }
            b'"' => Json::String(self.string()),
            _ => {
                let start = self.pos;
                while self.pos < self.bytes.len()
                    && (self.bytes[self.pos] == b'-' || self.bytes[self.pos].is_ascii_digit())
                {
                    self.pos += 1;
                }
                let text = std::str::from_utf8(&self.bytes[start..self.pos]).unwrap();
                Json::Integer(text.parse().unwrap_or_else(|_| panic!("bad number {text:?} at {start}")))
            }
        }
    }
}

/// A JSON class: (its class index c_J, cells, added, removed), mirrored into our chirality.
struct FigureShape {
    cells: Vec<Cell>,
    added: Vec<Cell>,
    removed: Vec<Cell>,
}

/// The figure's shapes keyed by OUR class index.
fn figure_shapes() -> BTreeMap<usize, FigureShape> {
    let path: PathBuf = [
        env!("CARGO_MANIFEST_DIR"),
        "..",
        "..",
        "shared",
        "reference",
        "hextile_classes_from_talk_figure.json",
    ]
    .iter()
    .collect();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut parser = Parser { bytes: text.as_bytes(), pos: 0 };
    let root = parser.value();
    assert!(matches!(root.get("note"), Json::String(note) if note.contains("3+4w")));
    let s = Subdivision::DEFAULT;
    // The figure's class formula c_J = (I + 27J) mod 37 is the residue mod 3 + 4ω
    // (3 + 4·27 = 111 ≡ 0), and its centres (3 + 4ω)·z_J mirror onto α·(ω⁵·conj(z_J)).
    let (t_figure, lambda) = (27, 37);
    assert_eq!((3 + 4 * t_figure) % lambda, 0);
    assert_eq!(s.mirror_alpha().conj(), s.alpha().rotate(5));
    let mirror = |v: Vec<Cell>| -> Vec<Cell> {
        let mut m: Vec<Cell> = v.into_iter().map(Cell::conj).collect();
        m.sort();
        m
    };
    let Json::Object(classes) = root.get("classes") else { panic!("classes") };
    let mut out = BTreeMap::new();
    for (key, v) in classes {
        let cj: i64 = key.parse().unwrap();
        let ours = s.class_of(Cell::new(cj, 0).conj().rotate(5)).index();
        let shape = FigureShape {
            cells: mirror(v.get("cells").cells()),
            added: mirror(v.get("added").cells()),
            removed: mirror(v.get("removed").cells()),
        };
        assert!(out.insert(ours, shape).is_none(), "two figure classes map to class {ours}");
    }
    assert_eq!(out.len(), 37);
    out
}

/// Reads the triplet assignment off the shapes: the word of (owner class, sequence) is the
/// set of row cells missing from the shape of the class that owns the row.
fn infer_triplets(shapes: &BTreeMap<usize, FigureShape>) -> Vec<Triplet> {
    let s = Subdivision::DEFAULT;
    let mut words: BTreeMap<(usize, usize), EdgeWord> = BTreeMap::new();
    for class in s.classes() {
        let shape = &shapes[&class.index()];
        for row in outgoing_rows(s) {
            let bits = row
                .cells
                .iter()
                .enumerate()
                .filter(|(_, d)| shape.cells.binary_search(d).is_err())
                .fold(0u16, |b, (k, _)| b | 1 << k);
            let owner = s.shifted_class(class, row.owner).index();
            assert!(words.insert((owner, row.sequence as usize), EdgeWord::from_bits(bits)).is_none());
        }
    }
    (0..37).map(|c| Triplet::new(4, words[&(c, 0)], words[&(c, 1)], words[&(c, 2)]).unwrap()).collect()
}

#[test]
fn talk_figure_shapes_are_reproduced_by_one_admissible_assignment() {
    let s = Subdivision::DEFAULT;
    let shapes = figure_shapes();
    let triplets = infer_triplets(&shapes);
    assert!(triplets.iter().all(|t| t.is_admissible()), "inferred triplets are admissible");
    assert!(triplets.iter().all(|&t| TripletCandidates::NonTrivialLastBitClear.admits(t)));
    let tiling = Hextiling::from_triplets(s, triplets.clone()).expect("valid");
    for class in s.classes() {
        let (ours, fig) = (tiling.shape(class), &shapes[&class.index()]);
        assert_eq!(ours.cells(), fig.cells, "{class}");
        assert_eq!(ours.added(), fig.added, "{class}");
        assert_eq!(ours.removed(), fig.removed, "{class}");
    }
    assert_eq!(talk_figure_triplets(), triplets, "the committed literal is the figure's assignment");
    // Statistics of the figure: 1 to 3 ones per word, 3 to 7 moved cells per shape (165 in
    // all, 4.46 on average), 37 distinct shapes.
    let ones: Vec<u32> = triplets.iter().map(|t| t.ones()).collect();
    assert_eq!((ones.iter().min(), ones.iter().max()), (Some(&1), Some(&3)));
    let moved: Vec<usize> = tiling.shapes().iter().map(|sh| sh.added().len()).collect();
    assert_eq!((moved.iter().min(), moved.iter().max()), (Some(&3), Some(&7)));
    assert_eq!(moved.iter().sum::<usize>(), 165);
    assert_eq!(Hextiling::new(s, ShuffleMode::TalkFigure).unwrap(), tiling);
    // Our seeded draws from the same set: E[ones per word] = (27·1 + 27·2 + 1·3)/55, so
    // 3·84/55 ≈ 4.58 moved cells per shape on average, like the figure's 4.46.
    let mean: f64 = (0..20)
        .map(|seed| {
            let t = Hextiling::new(
                s,
                ShuffleMode::Random { candidates: TripletCandidates::NonTrivialLastBitClear, seed },
            )
            .unwrap();
            t.shapes().iter().map(|sh| sh.added().len()).sum::<usize>() as f64 / 37.0
        })
        .sum::<f64>()
        / 20.0;
    // Standard error of the 20·37-draw mean ≈ 0.04 (per-draw sd of 3 words' ones ≈ 0.9·√3/√740... ).
    assert!((mean - 3.0 * 84.0 / 55.0).abs() < 0.2, "{mean}");
    assert!(Hextiling::new(Subdivision::new(3).unwrap(), ShuffleMode::TalkFigure).is_err());
    let distinct: std::collections::BTreeSet<&[Cell]> = tiling.shapes().iter().map(|sh| sh.cells()).collect();
    assert_eq!(distinct.len(), 37);
}
