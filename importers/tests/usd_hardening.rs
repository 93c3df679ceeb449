//! The USD importer on crafted hostile files (docs/architecture.md § Hardening): each
//! must give a clear error naming the file and the cause (or limit), quickly, without
//! aborting the process, overflowing the stack or reading what it may not.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

use gait_importers::usd::{self, UsdError};
use gait_importers::{AssetAccess, AssetError, Limit, LoadLimits, LoadOptions};

/// A fresh folder under the system temp dir, unique to this process and test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gait-usd-hardening-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Loads `path` under `options` after the recording hook is in place; the error's text.
fn load_err(path: &Path, options: &LoadOptions) -> (UsdError, String) {
    recording_hook();
    let started = Instant::now();
    let e = usd::load_with_options(path, options).expect_err("the crafted file must be refused");
    assert!(started.elapsed() < Duration::from_secs(20), "{}: took {:?}", path.display(), started.elapsed());
    let msg = e.to_string();
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    assert!(msg.contains(&name), "the error names the file {name}: {msg}");
    (e, msg)
}

const TRIANGLE: &str = "def Mesh \"Tri\" {\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n int[] faceVertexCounts = [3]\n int[] faceVertexIndices = [0, 1, 2]\n}\n";

// ---------------------------------------------------------------------------------------
// Panic hook: a hook the test installs first sees every panic but the quiet ones.

static MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());
static HOOK: Once = Once::new();

/// Installs, once and before any load in this binary, a hook that records panic messages
/// (and forwards them to the default hook).
fn recording_hook() {
    HOOK.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let msg = info.payload().downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| info.payload().downcast_ref::<String>().cloned()).unwrap_or_default();
            MESSAGES.lock().unwrap_or_else(|p| p.into_inner()).push(msg);
            default(info);
        }));
    });
}

fn seen(msg: &str) -> bool {
    MESSAGES.lock().unwrap_or_else(|p| p.into_inner()).iter().any(|m| m == msg)
}

#[test]
fn concurrent_loads_keep_the_hosts_panic_hook() {
    recording_hook();
    let dir = temp_dir("hook");
    let good = write(&dir, "good.usda", format!("#usda 1.0\n{TRIANGLE}"));
    let usdc = dir.join("good.usdc");
    openusd::usd::Stage::open(good.to_str().unwrap()).unwrap().root_layer().export(usdc.to_str().unwrap()).unwrap();
    let mut damaged = std::fs::read(&usdc).unwrap();
    let n = damaged.len();
    damaged[n / 2..].iter_mut().for_each(|b| *b ^= 0x5A);
    let damaged = write(&dir, "damaged.usdc", damaged);
    let files = [good, usdc, damaged];
    std::thread::scope(|s| {
        for t in 0..8 {
            let files = &files;
            s.spawn(move || {
                for k in 0..20 {
                    let f = &files[(t + k) % files.len()];
                    let r = usd::load(f);
                    if !f.ends_with("damaged.usdc") {
                        assert!(r.is_ok(), "{}: {:?}", f.display(), r.err());
                    }
                }
            });
        }
        s.spawn(|| {
            for k in 0..20 {
                let r = std::panic::catch_unwind(|| panic!("loud panic {k}"));
                assert!(r.is_err());
                // A quiet panic on this thread is caught and not reported.
                assert!(gait_runtime::panic::quietly(|| panic!("quiet panic {k}")).is_err());
                std::thread::sleep(Duration::from_millis(2));
            }
        });
    });
    for k in 0..20 {
        assert!(seen(&format!("loud panic {k}")), "the host's hook missed loud panic {k}");
        assert!(!seen(&format!("quiet panic {k}")), "quiet panic {k} was reported");
    }
    // Still installed afterwards.
    let _ = std::thread::spawn(|| panic!("after the loads")).join();
    assert!(seen("after the loads"));
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Crate files whose counts claim more than the file holds.

/// A crate file: header (version 0.8.0), `body` at offset 32, then a table of contents
/// of `sections` (name, start, size).
fn crate_file(body: &[u8], sections: &[(&str, u64, u64)]) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend(b"PXR-USDC");
    b.extend([0, 8, 0, 0, 0, 0, 0, 0]);
    b.extend((32 + body.len() as u64).to_le_bytes());
    b.extend([0u8; 8]);
    b.extend(body);
    b.extend((sections.len() as u64).to_le_bytes());
    for (name, start, size) in sections {
        let mut n = [0u8; 16];
        n[..name.len()].copy_from_slice(name.as_bytes());
        b.extend(n);
        b.extend(start.to_le_bytes());
        b.extend(size.to_le_bytes());
    }
    b
}

fn u64s(values: &[u64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn crate_tables_claiming_terabytes_are_refused_before_openusd_reads_them() {
    let dir = temp_dir("crate");
    let tb = 1u64 << 40;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        // A section that runs past the end of a ~100-byte file.
        ("section.usdc", crate_file(&[], &[("TOKENS", 32, tb)]), "runs past the end"),
        // TOKENS: a compressed block of a terabyte (openusd allocates it before reading).
        ("tokens.usdc", crate_file(&u64s(&[1, tb, tb]), &[("TOKENS", 32, 24)]), "compressed size 1099511627776"),
        // TOKENS: a terabyte of output from 4 compressed bytes.
        ("tokens_out.usdc", crate_file(&[u64s(&[1, tb, 4]), vec![0, 0x10, b'a', 0]].concat(), &[("TOKENS", 32, 28)]), "cannot come from 4 compressed bytes"),
        // STRINGS: 100 million string indices in a few bytes.
        ("strings.usdc", crate_file(&u64s(&[100_000_000]), &[("STRINGS", 32, 8)]), "claims 100000000 elements"),
        // PATHS: a terabyte of paths (24 bytes each in openusd).
        ("paths.usdc", crate_file(&u64s(&[tb, 0]), &[("PATHS", 32, 16)]), "PATHS claims 1099511627776 paths"),
        // 100 sections (openusd refuses >= 64 itself, but only after reading the count).
        ("toc.usdc", { let mut b = crate_file(&[], &[]); b.truncate(32); b.extend(u64s(&[100])); b }, "claims 100 sections"),
        // A version openusd panics on (todo!) rather than refusing.
        ("old.usdc", { let mut b = crate_file(&[], &[("TOKENS", 32, 0)]); b[9] = 3; b }, "crate version 0.3.0 is not supported"),
    ];
    for (name, bytes, cause) in cases {
        assert!(bytes.len() < 200, "{name} is a small file");
        let path = write(&dir, name, bytes);
        let (e, msg) = load_err(&path, &LoadOptions::default());
        assert!(matches!(e, UsdError::CorruptCrate { .. }), "{name}: {e:?}");
        assert!(msg.contains("corrupt binary USD data") && msg.contains(cause), "{name}: {msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Sets the element count of the first uncompressed vec3f array (the points) of the crate
/// starting at `start` to 2^40.
fn inflate_points(bytes: &mut [u8], start: usize) {
    let file = openusd::usdc::CrateFile::open(Cursor::new(&bytes[start..])).unwrap();
    let rep = file.fields.iter().map(|f| f.value_rep.0).find(|r| r >> 63 == 1 && (r >> 62) & 1 == 0 && (r >> 48) & 0xFF == 24).unwrap();
    let at = start + (rep & ((1 << 48) - 1)) as usize;
    assert_eq!(u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()), 3);
    bytes[at..at + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
}

#[test]
fn an_array_claiming_terabytes_is_refused_in_a_usdc_and_a_referenced_layer() {
    let dir = temp_dir("array");
    let usda = write(&dir, "src.usda", format!("#usda 1.0\n{TRIANGLE}"));
    let usdc = dir.join("big.usdc");
    openusd::usd::Stage::open(usda.to_str().unwrap()).unwrap().root_layer().export(usdc.to_str().unwrap()).unwrap();
    assert!(usd::load(&usdc).is_ok());
    let mut bytes = std::fs::read(&usdc).unwrap();
    inflate_points(&mut bytes, 0);
    std::fs::write(&usdc, &bytes).unwrap();
    let (_, msg) = load_err(&usdc, &LoadOptions::default());
    assert!(msg.contains("claims 1099511627776 elements"), "{msg}");
    // The same layer referenced from a text stage: checked before its values are read.
    let root = write(&dir, "root.usda", "#usda 1.0\ndef Xform \"W\" (references = @./big.usdc@</Tri>) {}\n");
    let (e, msg) = load_err(&root, &LoadOptions::default());
    assert!(matches!(e, UsdError::CorruptCrate { .. }) && msg.contains("big.usdc"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn decoded_size_counts_against_max_file_bytes() {
    let dir = temp_dir("decoded");
    let usda = write(&dir, "src.usda", format!("#usda 1.0\n{TRIANGLE}"));
    let usdc = dir.join("s.usdc");
    openusd::usd::Stage::open(usda.to_str().unwrap()).unwrap().root_layer().export(usdc.to_str().unwrap()).unwrap();
    let len = std::fs::metadata(&usdc).unwrap().len();
    let options = LoadOptions { limits: LoadLimits { max_file_bytes: len + 16, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&usdc, &options);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::FileBytes), "{msg}");
    assert!(msg.contains("max_file_bytes"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Mesh counts.

#[test]
fn int64_face_counts_whose_sum_wraps_skip_the_mesh_with_a_warning() {
    let dir = temp_dir("wrap");
    let big = 1u64 << 62;
    // 3 * 2^62 + (2^62 + 3) wraps to 3 in 64 bits; a uniform primvar would then expand
    // each face to 2^62 corners.
    let text = format!(
        "#usda 1.0\ndef Mesh \"Wrap\" {{\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n int64[] faceVertexCounts = [{big}, {big}, {big}, {}]\n int[] faceVertexIndices = [0, 1, 2]\n normal3f[] normals = [(0,0,1), (0,0,1), (0,0,1), (0,0,1)] (interpolation = \"uniform\")\n}}\n{TRIANGLE}",
        big + 3
    );
    let path = write(&dir, "wrap.usda", text);
    recording_hook();
    let scene = usd::load(&path).expect("the other mesh loads");
    assert_eq!(scene.meshes.len(), 1, "only the well-formed mesh");
    let w = scene.metadata.warnings.join("\n");
    assert!(w.contains("/Wrap: mesh skipped: faceVertexCounts sum to more than 2^64"), "{w}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Instancing.

fn instancer(name: &str, proto: &str, n: usize, body: &str) -> String {
    let idx = vec!["0"; n].join(", ");
    let pos = (0..n).map(|i| format!("({i}, 0, 0)")).collect::<Vec<_>>().join(", ");
    format!("def PointInstancer \"{name}\" {{\n rel prototypes = [<{proto}>]\n int[] protoIndices = [{idx}]\n point3f[] positions = [{pos}]\n{body}}}\n")
}

#[test]
fn an_instancer_that_instances_itself_or_an_ancestor_is_a_cycle() {
    let dir = temp_dir("cycle");
    let own = write(&dir, "self.usda", format!("#usda 1.0\n{}", instancer("I", "/I", 2, "")));
    let (e, msg) = load_err(&own, &LoadOptions::default());
    assert!(matches!(e, UsdError::InstancerCycle { .. }), "{e:?}");
    assert!(msg.contains("PointInstancer /I has prototype /I") && msg.contains("instancing cycle"), "{msg}");
    let ancestor = write(&dir, "ancestor.usda", format!("#usda 1.0\ndef Xform \"W\" {{\n{}}}\n", instancer("I", "/W", 2, "")));
    let (_, msg) = load_err(&ancestor, &LoadOptions::default());
    assert!(msg.contains("prototype /W") && msg.contains("instancing cycle"), "{msg}");
    // Two instancers instancing each other's ancestors.
    let mutual = format!(
        "#usda 1.0\ndef Xform \"A\" {{\n{}}}\ndef Xform \"B\" {{\n{}}}\n",
        instancer("IA", "/B", 1, ""),
        instancer("IB", "/A", 1, "")
    );
    let mutual = write(&dir, "mutual.usda", mutual);
    let (_, msg) = load_err(&mutual, &LoadOptions::default());
    assert!(msg.contains("instancing cycle"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `levels` nested instancers of `n` instances each, a cube at the bottom: n^levels cubes.
fn nested_instancers(levels: usize, n: usize) -> String {
    let mut body = "def Cube \"Box\" { double size = 0.5 }\n".to_string();
    let mut paths: Vec<String> = (0..levels).map(|l| (0..=l).map(|k| format!("/L{k}/P")).collect::<String>()).collect();
    paths.reverse();
    for (i, proto) in paths.iter().enumerate() {
        let l = levels - 1 - i;
        body = instancer(&format!("L{l}"), proto, n, &format!("def Xform \"P\" {{\n{body}}}\n"));
    }
    format!("#usda 1.0\n{body}")
}

#[test]
fn nested_instancers_that_multiply_hit_the_instance_and_triangle_limits() {
    let dir = temp_dir("multiply");
    // 10^6 cubes from a ~2 KB file.
    let path = write(&dir, "nested.usda", nested_instancers(6, 10));
    assert!(std::fs::metadata(&path).unwrap().len() < 4096);
    let few = LoadOptions { limits: LoadLimits { max_instances: 1000, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&path, &few);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::Instances), "{e:?}");
    assert!(msg.contains("load limit max_instances exceeded") && msg.contains("the limit is 1000"), "{msg}");
    let tris = LoadOptions { limits: LoadLimits { max_triangles: 100, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&path, &tris);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::Triangles), "{msg}");
    // Under the limits the expansion is exact: 10^2 cubes of 12 triangles.
    let small = write(&dir, "small.usda", nested_instancers(2, 10));
    let scene = usd::load(&small).unwrap();
    assert_eq!(scene.meshes.len(), 100);
    assert_eq!(scene.triangle_count(), 1200);
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Nesting depth.

fn nested_prims(depth: usize) -> String {
    format!("#usda 1.0\n{}{}", "def Xform \"N\" {\n".repeat(depth), "}\n".repeat(depth))
}

#[test]
fn deeply_nested_text_is_refused_fast_and_moderate_nesting_loads() {
    let dir = temp_dir("deep");
    for depth in [10_000usize, 2_000, 257] {
        let path = write(&dir, &format!("deep{depth}.usda"), nested_prims(depth));
        let started = Instant::now();
        let (e, msg) = load_err(&path, &LoadOptions::default());
        assert!(started.elapsed() < Duration::from_secs(2), "depth {depth}: {:?}", started.elapsed());
        assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::NestingDepth), "{e:?}");
        assert!(msg.contains("load limit max_nesting_depth exceeded") && msg.contains("the limit is 256"), "{msg}");
    }
    // 200 levels pass the pre-scan; the reader thread's stack holds openusd's recursion
    // and the walk, and the innermost mesh is found.
    let ok = format!("#usda 1.0\n{}{TRIANGLE}{}", "def Xform \"N\" {\n".repeat(200), "}\n".repeat(200));
    let path = write(&dir, "deep200.usda", ok);
    let started = Instant::now();
    let scene = usd::load(&path).unwrap();
    assert_eq!(scene.meshes.len(), 1);
    eprintln!("200 nested prims loaded in {:?}", started.elapsed());
    // A lower limit is honored.
    let shallow = LoadOptions { limits: LoadLimits { max_nesting_depth: 50, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (_, msg) = load_err(&path, &shallow);
    assert!(msg.contains("max_nesting_depth"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_deep_prim_hierarchy_in_a_crate_file_is_refused() {
    let dir = temp_dir("deepc");
    let src = write(&dir, "deep.usda", nested_prims(250));
    let usdc = dir.join("deep.usdc");
    // openusd's parser recurses per level: exported on a thread with a large stack.
    let (s, u) = (src.clone(), usdc.clone());
    std::thread::Builder::new()
        .stack_size(usd::READER_STACK_BYTES)
        .spawn(move || openusd::usd::Stage::open(s.to_str().unwrap()).unwrap().root_layer().export(u.to_str().unwrap()).unwrap())
        .unwrap()
        .join()
        .unwrap();
    assert!(usd::load(&usdc).is_ok());
    let shallow = LoadOptions { limits: LoadLimits { max_nesting_depth: 100, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&usdc, &shallow);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::NestingDepth), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// USDZ packages.

/// CRC-32 (IEEE), bit by bit.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A zip of `entries` (name, data, method, stated uncompressed size); method 0 stores.
fn zip(entries: &[(&str, &[u8], u16, u32)]) -> Vec<u8> {
    let mut z = Vec::new();
    let mut central = Vec::new();
    for (name, data, method, size) in entries {
        let offset = z.len() as u32;
        let crc = crc32(data);
        let header = |sig: u32, central: bool| {
            let mut h = Vec::new();
            h.extend(sig.to_le_bytes());
            if central {
                h.extend(20u16.to_le_bytes());
            }
            h.extend([20, 0, 0, 0]);
            h.extend(method.to_le_bytes());
            h.extend([0; 4]);
            h.extend(crc.to_le_bytes());
            h.extend((data.len() as u32).to_le_bytes());
            h.extend(size.to_le_bytes());
            h.extend((name.len() as u16).to_le_bytes());
            h.extend([0, 0]);
            if central {
                h.extend([0; 10]);
                h.extend(offset.to_le_bytes());
            }
            h.extend(name.as_bytes());
            h
        };
        let local = header(0x0403_4b50, false);
        central.extend(header(0x0201_4b50, true));
        z.extend(local);
        z.extend(*data);
    }
    let cd = z.len() as u32;
    z.extend(&central);
    z.extend(0x0605_4b50u32.to_le_bytes());
    z.extend([0, 0, 0, 0]);
    z.extend((entries.len() as u16).to_le_bytes());
    z.extend((entries.len() as u16).to_le_bytes());
    z.extend((central.len() as u32).to_le_bytes());
    z.extend(cd.to_le_bytes());
    z.extend([0, 0]);
    z
}

#[test]
fn usdz_with_compressed_or_oversized_entries_is_refused_and_stored_ones_load() {
    let dir = temp_dir("usdz");
    let layer = format!("#usda 1.0\n{TRIANGLE}");
    let good = write(&dir, "good.usdz", zip(&[("root.usda", layer.as_bytes(), 0, layer.len() as u32)]));
    assert_eq!(usd::load(&good).unwrap().meshes.len(), 1);
    // A deflated entry claiming 4 GB (a zip bomb's shape): refused before inflating.
    let bomb = write(&dir, "bomb.usdz", zip(&[("root.usda", &[0x4b, 0x04, 0x00], 8, u32::MAX - 1)]));
    let (e, msg) = load_err(&bomb, &LoadOptions::default());
    assert!(matches!(e, UsdError::Package { .. }), "{e:?}");
    assert!(msg.contains("invalid USDZ package") && msg.contains("\"root.usda\" is compressed (zip method 8)"), "{msg}");
    // A package over max_file_bytes is not read (its entries, stored, are no larger).
    let pad = vec![b' '; 4000];
    let big = [layer.as_bytes(), &pad].concat();
    let path = write(&dir, "big.usdz", zip(&[("root.usda", &big, 0, big.len() as u32)]));
    let options = LoadOptions { limits: LoadLimits { max_file_bytes: 1000, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&path, &options);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::FileBytes), "{e:?}");
    assert!(msg.contains("big.usdz") && msg.contains("max_file_bytes") && msg.contains("the limit is 1000"), "{msg}");
    // An entry whose stated size runs past the package.
    let short = write(&dir, "short.usdz", zip(&[("root.usda", layer.as_bytes(), 0, 1 << 20)]));
    let (_, msg) = load_err(&short, &LoadOptions::default());
    assert!(msg.contains("invalid USDZ package") && msg.contains("root.usda"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_root_layer_over_max_file_bytes_is_refused() {
    let dir = temp_dir("filebytes");
    let path = write(&dir, "s.usda", format!("#usda 1.0\n{TRIANGLE}"));
    let options = LoadOptions { limits: LoadLimits { max_file_bytes: 20, ..LoadLimits::default() }, ..LoadOptions::default() };
    let (e, msg) = load_err(&path, &options);
    assert!(matches!(&e, UsdError::Limit(l) if l.limit == Limit::FileBytes), "{e:?}");
    assert!(msg.contains("max_file_bytes") && msg.contains("the limit is 20"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// The asset root.

#[test]
fn assets_outside_the_root_are_refused_unless_allowed() {
    let base = temp_dir("root");
    let dir = base.join("scene");
    write(&base, "outside.usda", format!("#usda 1.0\n{TRIANGLE}"));
    write(&dir, "sub/inside.usda", format!("#usda 1.0\n{TRIANGLE}"));
    let outside_abs = base.join("outside.usda");
    let anywhere = LoadOptions { assets: AssetAccess::Anywhere, ..LoadOptions::default() };

    // Inside the root (a subfolder, and `..` that stays inside) loads.
    let inside = write(&dir, "inside_ref.usda", "#usda 1.0\ndef \"W\" (references = @./sub/../sub/inside.usda@</Tri>) {}\n");
    assert_eq!(usd::load(&inside).unwrap().meshes.len(), 1);

    let cases: Vec<(&str, String, &str)> = vec![
        ("sublayer.usda", "#usda 1.0\n(subLayers = [@../outside.usda@])\n".to_string(), "\"../outside.usda\""),
        ("absolute.usda", format!("#usda 1.0\ndef Xform \"W\" (references = @{}@</Tri>) {{}}\n", outside_abs.display()), "outside.usda"),
        ("payload.usda", "#usda 1.0\ndef Xform \"W\" (payload = @file:///etc/hostname@) {}\n".to_string(), "file:///etc/hostname"),
        ("zero.usda", "#usda 1.0\ndef Xform \"W\" (references = @/dev/zero@</A>) {}\n".to_string(), "/dev/zero"),
    ];
    for (name, text, asset) in &cases {
        let path = write(&dir, name, text);
        let (e, msg) = load_err(&path, &LoadOptions::default());
        assert!(matches!(e, UsdError::Asset(AssetError::OutsideRoot { .. })), "{name}: {e:?}");
        assert!(msg.contains("is outside the asset root") && msg.contains(asset), "{name}: {msg}");
    }
    // Allowed: the outside layer is read; /dev/zero is still refused, as not a regular file.
    assert_eq!(usd::load_with_options(&dir.join("sublayer.usda"), &anywhere).unwrap().meshes.len(), 1);
    let (e, msg) = load_err(&dir.join("zero.usda"), &anywhere);
    assert!(matches!(e, UsdError::Asset(AssetError::NotRegularFile { .. })), "{e:?}");
    assert!(msg.contains("/dev/zero is not a regular file"), "{msg}");

    // A texture outside the root.
    write(&base, "tex.png", [0u8; 8]);
    let tex = format!(
        "#usda 1.0\ndef Mesh \"M\" (prepend apiSchemas = [\"MaterialBindingAPI\"]) {{\n point3f[] points = [(0,0,0), (1,0,0), (0,1,0)]\n int[] faceVertexCounts = [3]\n int[] faceVertexIndices = [0, 1, 2]\n rel material:binding = </Mat>\n}}\ndef Material \"Mat\" {{\n token outputs:surface.connect = </Mat/S.outputs:surface>\n def Shader \"S\" {{\n uniform token info:id = \"UsdPreviewSurface\"\n color3f inputs:diffuseColor.connect = </Mat/T.outputs:rgb>\n token outputs:surface\n }}\n def Shader \"T\" {{\n uniform token info:id = \"UsdUVTexture\"\n asset inputs:file = @../tex.png@\n float3 outputs:rgb\n }}\n}}\n"
    );
    let path = write(&dir, "texture.usda", tex);
    let (_, msg) = load_err(&path, &LoadOptions::default());
    assert!(msg.contains("\"../tex.png\"") && msg.contains("outside the asset root"), "{msg}");

    // A symlink inside the root that points outside it.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&outside_abs, dir.join("link.usda")).unwrap();
        let path = write(&dir, "symlink.usda", "#usda 1.0\n(subLayers = [@./link.usda@])\n");
        let (e, _) = load_err(&path, &LoadOptions::default());
        assert!(matches!(e, UsdError::Asset(AssetError::OutsideRoot { .. })), "{e:?}");
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// A fuzz finding (usda_import): `xformOpOrder` naming `xformOp:}ranslate:scalePivot`
/// made openusd's path walk spin forever when the attribute was looked up. Entries that
/// are no property names are skipped with a warning before openusd sees them.
#[test]
fn malformed_xform_op_names_are_skipped_not_looked_up() {
    let dir = temp_dir("xform-op-name");
    let file = write(
        &dir,
        "op.usda",
        "#usda 1.0\ndef Mesh \"mesh\"\n{\n    int[] faceVertexCounts = [3]\n    int[] faceVertexIndices = [0, 1, 2]\n    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n    double3 xformOp:translate = (1, 2, 3)\n    uniform token[] xformOpOrder = [\"xformOp:}ranslate:scalePivot\", \"xformOp:translate\", \"xformOp:a b\"]\n}\n",
    );
    let started = Instant::now();
    let scene = usd::load(&file).expect("the mesh loads");
    assert!(started.elapsed() < Duration::from_secs(20), "took {:?}", started.elapsed());
    assert_eq!(scene.meshes.len(), 1);
    let warned: Vec<_> = scene.metadata.warnings.iter().filter(|w| w.contains("is not a property name")).collect();
    assert_eq!(warned.len(), 2, "{:?}", scene.metadata.warnings);
    // The valid op still applies: the triangle moved by (1, 2, 3) stage units
    // (centimeters, USD's default), so its least x is 0.01 m.
    let min_x = scene.meshes[0].positions.iter().map(|p| p.x).fold(f32::INFINITY, f32::min);
    assert!((min_x - 0.01).abs() < 1e-6, "{min_x}");
}

/// A fuzz finding (usdc_import): a prim reached through an inherit arc that inherits
/// itself made openusd recurse until the stack overflowed (an abort, whatever the reader
/// thread's stack). Cycles of inherit and specialize arcs are refused before composing.
#[test]
fn inherit_cycles_are_refused_before_composition() {
    let dir = temp_dir("inherit-cycle");
    for (name, body) in [
        ("reached.usda", "def Scope \"W\" { def Xform \"b\" ( inherits = [</W/c>] ) {} def Xform \"c\" ( inherits = [</W/c>] ) {} }"),
        ("ring.usda", "def Xform \"A\" ( specializes = </B> ) { def Xform \"C\" ( inherits = </A> ) {} }\ndef Xform \"B\" ( inherits = </A/C> ) {}"),
        // A fuzz finding (usda_import): a relative target naming the prim's own child.
        ("descendant.usda", "def Scope \"W\" { def Xform \"r\" ( specializes = <x> ) { def \"x\" {} } }"),
        ("ancestor.usda", "def Scope \"W\" { def Xform \"r\" { def \"x\" ( inherits = </W> ) {} } }"),
    ] {
        let file = write(&dir, name, format!("#usda 1.0\n{body}\n"));
        let (_, text) = load_err(&file, &LoadOptions::default());
        assert!(text.contains(name) && text.contains("form a cycle"), "{name}: {text}");
    }
    // Arcs without a cycle still compose.
    let file = write(&dir, "fine.usda", "#usda 1.0\nclass \"K\" { double3 xformOp:translate = (1, 0, 0)\n uniform token[] xformOpOrder = [\"xformOp:translate\"] }\ndef Cube \"a\" ( inherits = </K> ) {}\ndef Cube \"b\" ( inherits = </a> ) {}\n");
    assert_eq!(usd::load(&file).expect("no cycle").meshes.len(), 2);
}

/// A fuzz finding (usda_import): openusd's text reader took a quoted prim name holding a
/// newline and a `}`, and its instancing walk over that path recursed until the stack
/// overflowed. Spec paths that are not made of identifiers are refused.
#[test]
fn spec_paths_that_are_not_identifiers_are_refused() {
    let dir = temp_dir("spec-path");
    let file = write(&dir, "names.usda", "#usda 1.0\ndef Scope \"W\"\n{\n    def Cube \"a\" {}\n    def Xform \"b \n}\nc\" ( references = </W/a> ) {}\n}\n");
    let (_, text) = load_err(&file, &LoadOptions::default());
    assert!(text.contains("not made of USD identifiers"), "{text}");
    // Variant selections and namespaced properties are identifiers.
    let file = write(&dir, "fine.usda", "#usda 1.0\ndef Xform \"A\" ( variants = { string look = \"red-1\" } prepend variantSets = \"look\" )\n{\n    variantSet \"look\" = { \"red-1\" { def Cube \"C\" { color3f[] primvars:displayColor = [(1, 0, 0)] } } }\n}\n");
    assert_eq!(usd::load(&file).expect("identifiers only").meshes.len(), 1);
}

/// A fuzz finding (usda_import): a reference target that ran over NULs and parentheses
/// to the next `>` made openusd's relocation check walk parent paths forever (a hang of
/// minutes). Arc and relationship targets that are not made of identifiers are refused;
/// relative ones are not.
#[test]
fn arc_targets_that_are_not_identifiers_are_refused_and_relative_ones_load() {
    let dir = temp_dir("arc-target");
    let cube = "def Cube \"a\" {}\n";
    for (name, arc) in [
        ("nul.usda", "references = </W/a\0\0 (5, 6), (9, \0f[] x = [(0.8, 0)]\n    double3 y = (3, 0, 0)\n}\n    def \"d\" ( references = </W/a>"),
        ("payload.usda", "payload = </W/a b>"),
        ("inherit.usda", "inherits = </W/a (x)>"),
    ] {
        let file = write(&dir, name, format!("#usda 1.0\ndef Scope \"W\"\n{{\n    {cube}    def \"c\" (\n        {arc}\n    )\n    {{\n    }}\n}}\n"));
        let started = Instant::now();
        let (_, text) = load_err(&file, &LoadOptions::default());
        assert!(started.elapsed() < Duration::from_secs(20), "took {:?}", started.elapsed());
        assert!(text.contains(name) && text.contains("not made of USD identifiers"), "{text}");
    }
    let file = write(
        &dir,
        "relative.usda",
        "#usda 1.0\ndef Scope \"W\"\n{\n    def Cube \"a\" {}\n    class \"K\" {}\n    def \"b\" ( references = <../a> inherits = <../K> ) { rel material:binding = <../M> }\n    def Material \"M\" {}\n}\n",
    );
    // Refused neither by the check nor by openusd (which, unlike Pixar's USD, composes no
    // relative reference target in prim metadata: "b" stays empty).
    assert!(!usd::load(&file).expect("relative targets pass the check").meshes.is_empty());
}
