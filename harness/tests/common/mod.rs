//! Helpers shared by the integration tests: scratch folders, and reading the raw-appended VTK
//! files that `harness::vtk` writes back with vtkio (see `vtk_roundtrip.rs` for why vtkio
//! needs them re-encoded as base64 first).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use vtkio::model::{Attribute, ElementType, IOBuffer};

/// A fresh, unique scratch directory under the system temp dir.
pub fn scratch_dir(tag: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!(
        "geoflow-vtk-{tag}-{}-{nanos}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Deterministic pseudo-random numbers in [0, 1) (SplitMix64), no extra crates.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub fn f64s(buf: &IOBuffer) -> &[f64] {
    match buf {
        IOBuffer::F64(v) => v,
        other => panic!("expected Float64 data, got {other:?}"),
    }
}

pub fn num_comp(elem: &ElementType) -> u32 {
    match elem {
        ElementType::Scalars { num_comp, .. } | ElementType::Generic(num_comp) => *num_comp,
        ElementType::Vectors | ElementType::Normals => 3,
        other => panic!("unexpected element type {other:?}"),
    }
}

/// Finds the point/cell data array called `name`; vtkio silently drops arrays it could
/// not decode, so a missing array means a broken file.
pub fn array<'a>(attrs: &'a [Attribute], name: &str) -> (&'a ElementType, &'a IOBuffer) {
    let names: Vec<_> = attrs
        .iter()
        .map(|a| match a {
            Attribute::DataArray(d) => d.name.clone(),
            Attribute::Field { name, .. } => name.clone(),
        })
        .collect();
    for a in attrs {
        if let Attribute::DataArray(d) = a {
            if d.name == name {
                return (&d.elem, &d.data);
            }
        }
    }
    panic!("array {name:?} not found; arrays read back: {names:?}");
}

pub fn assert_no_tmp_left(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name();
        assert!(
            !name.to_string_lossy().ends_with(".tmp"),
            "temporary file {name:?} left behind"
        );
    }
}

/// Bytes after the `_` marker of the raw appended block, up to the closing tags.
pub fn appended_bytes(file: &[u8]) -> (&str, &[u8]) {
    let tag = b"<AppendedData encoding=\"raw\">";
    let at = file
        .windows(tag.len())
        .position(|w| w == tag)
        .expect("no raw AppendedData");
    let head = std::str::from_utf8(&file[..at]).expect("XML head is not UTF-8");
    let rest = &file[at + tag.len()..];
    let underscore = rest.iter().position(|&b| b == b'_').unwrap();
    assert!(rest[..underscore].iter().all(u8::is_ascii_whitespace));
    let tail = b"\n  </AppendedData>\n</VTKFile>\n";
    assert!(
        rest.ends_with(tail),
        "file does not end with the closing tags"
    );
    (head, &rest[underscore + 1..rest.len() - tail.len()])
}

pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for i in 0..4 {
            if i <= c.len() {
                out.push(A[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Reads a file written by `harness::vtk` with vtkio, via the base64 re-encoding described at
/// the top. Checks on the way that the `offset`s, in order, point at consecutive arrays whose
/// `u64` byte-count prefixes tile the raw block exactly. Returns the model and the raw block.
pub fn import(path: &Path) -> (vtkio::Vtk, Vec<u8>) {
    let file = std::fs::read(path).unwrap();
    let (head, raw) = appended_bytes(&file);
    assert!(head.contains(r#"byte_order="LittleEndian" header_type="UInt64""#));

    let mut xml = String::new();
    let mut b64 = String::new();
    let mut expected_offset = 0usize;
    let mut rest = head;
    while let Some(i) = rest.find("offset=\"") {
        xml.push_str(&rest[..i]);
        let digits = &rest[i + 8..];
        let end = digits.find('"').unwrap();
        let offset: usize = digits[..end].parse().unwrap();
        assert_eq!(offset, expected_offset, "arrays must be consecutive");
        let len = u64::from_le_bytes(raw[offset..offset + 8].try_into().unwrap()) as usize;
        let chunk = &raw[offset..offset + 8 + len];
        xml.push_str(&format!("offset=\"{}\"", b64.len()));
        b64.push_str(&base64(chunk));
        expected_offset = offset + 8 + len;
        rest = &digits[end + 1..];
    }
    xml.push_str(rest);
    assert_eq!(
        expected_offset,
        raw.len(),
        "raw block has unreferenced bytes"
    );
    xml.push_str(&format!(
        "<AppendedData encoding=\"base64\">\n   _{b64}\n  </AppendedData>\n</VTKFile>\n"
    ));
    let vtk = vtkio::Vtk::parse_xml(xml.as_bytes())
        .unwrap_or_else(|e| panic!("vtkio failed to read {}: {e}", path.display()));
    (vtk, raw.to_vec())
}

/// A scratch folder with its own cache (`GEOFLOW_CACHE`) and the options of
/// `harness cost --size ci` writing its report there.
pub fn cost_ci(tag: &str) -> (PathBuf, harness::cost::CostOptions) {
    let dir = scratch_dir(tag);
    std::env::set_var("GEOFLOW_CACHE", dir.join("cache"));
    let opts = harness::cost::CostOptions {
        size: "ci".into(),
        report_dir: dir.join("reports"),
        progress: false,
        fresh: false,
        rerun_loaded: false,
    };
    (dir, opts)
}

/// The discretisation error of a DEM ladder falls from its coarsest rung to the next by more
/// than the two rungs' seed spreads together (issue 7's criterion for the `ci` ladders).
pub fn assert_falls_beyond_spread(l: &harness::cost::Ladder) {
    assert!(l.rungs.iter().all(|g| g.runs >= 3), "3 seeds per DEM rung");
    let (c, m) = (&l.rungs[0], &l.rungs[1]);
    assert!(
        c.disc.0 - m.disc.0 > c.disc.1 + m.disc.1,
        "{:?}: the error must fall beyond the seed spread: {:?} → {:?}",
        l.knob,
        c.disc,
        m.disc
    );
}
