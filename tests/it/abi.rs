//! The library ABI is a contract: the public names and signatures of `--emit library` are
//! recorded per version and minor version in `tests/abi/v<N>.<M>.txt`. If a name of an earlier
//! minor version of the same version changes or disappears, this test fails: bump
//! `sdfc_wgsl::ABI_VERSION`. Additions keep code written against the version working, so they
//! keep the version but bump `sdfc_wgsl::ABI_MINOR` (a host can test `SDFC_ABI_MINOR` for
//! them), and the new surface is recorded (`SDFC_BLESS=1`), so that each file is the whole
//! surface of its minor version.

use crate::support::*;

/// The public surface: every `fn`, `struct` (with fields) and `const` whose name is not internal
/// (`sdfc_d<N>`, `sdfc_h<N>` node functions and chunks, primitive and blend helpers).
fn surface(wgsl: &str) -> String {
    let module = sdfc_wgsl::validate(wgsl).unwrap();
    let scalar = |s: naga::Scalar| match s.kind {
        naga::ScalarKind::Float => "f32",
        naga::ScalarKind::Uint => "u32",
        naga::ScalarKind::Sint => "i32",
        naga::ScalarKind::Bool => "bool",
        _ => "?",
    };
    let ty = |h: naga::Handle<naga::Type>| match (&module.types[h].name, &module.types[h].inner) {
        (Some(n), _) => n.clone(),
        (None, naga::TypeInner::Scalar(s)) => scalar(*s).to_string(),
        (None, naga::TypeInner::Vector { size, scalar: s }) => format!("vec{}<{}>", *size as u8, scalar(*s)),
        (None, other) => format!("{other:?}"),
    };
    let internal = |name: &str| {
        let rest = name.strip_prefix("sdfc_").unwrap_or(name);
        (rest.starts_with('d') || rest.starts_with('h')) && rest[1..].chars().next().is_some_and(|c| c.is_ascii_digit())
            || sdfc_wgsl::emit::is_helper(name)
    };
    let mut lines = vec![];
    for (_, f) in module.functions.iter() {
        let name = f.name.clone().unwrap();
        if internal(&name) {
            continue;
        }
        let args: Vec<String> = f.arguments.iter().map(|a| format!("{}: {}", a.name.clone().unwrap(), ty(a.ty))).collect();
        let ret = f.result.as_ref().map(|r| ty(r.ty)).unwrap_or_default();
        lines.push(format!("fn {name}({}) -> {ret}", args.join(", ")));
    }
    for (_, t) in module.types.iter() {
        if let (Some(name), naga::TypeInner::Struct { members, .. }) = (&t.name, &t.inner) {
            let fields: Vec<String> = members.iter().map(|m| format!("{}: {}", m.name.clone().unwrap(), ty(m.ty))).collect();
            lines.push(format!("struct {name} {{ {} }}", fields.join(", ")));
        }
    }
    for (_, c) in module.constants.iter() {
        lines.push(format!("const {}: {}", c.name.clone().unwrap(), ty(c.ty)));
    }
    lines.sort();
    lines.join("\n") + "\n"
}

#[test]
fn abi_changes_bump_the_version() {
    // A scene with one param, so that `SdfcInputs` shows how params appear.
    let dir = scratch("abi");
    let scene = dir.join("abi.sdf");
    std::fs::write(&scene, "param radius = 1 in 0..2\nscene { sphere(radius) }\n").unwrap();
    let run = sdfc(&["compile", scene.to_str().unwrap(), "--emit", "library"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let got = surface(&run.stdout);
    let (version, minor) = (sdfc_wgsl::ABI_VERSION, sdfc_wgsl::ABI_MINOR);
    assert!(run.stdout.contains(&format!("const SDFC_ABI_VERSION: u32 = {version}u;")));
    assert!(run.stdout.contains(&format!("const SDFC_ABI_MINOR: u32 = {minor}u;")));
    let have: std::collections::BTreeSet<&str> = got.lines().collect();
    // Every earlier minor version's names are still there, unchanged.
    for m in 0..minor {
        let path = root().join(format!("tests/abi/v{version}.{m}.txt"));
        let Ok(want) = std::fs::read_to_string(&path) else { continue };
        let gone: Vec<&str> = want.lines().filter(|l| !have.contains(l)).collect();
        assert!(
            gone.is_empty(),
            "names of ABI v{version}.{m} changed or were removed: bump SDFC_ABI_VERSION to {}\n{}",
            version + 1,
            gone.join("\n")
        );
    }
    let path = root().join(format!("tests/abi/v{version}.{minor}.txt"));
    if std::env::var_os("SDFC_BLESS").is_some() {
        std::fs::write(&path, &got).unwrap();
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|_| panic!("no recorded surface for ABI v{version}.{minor}: {} (SDFC_BLESS=1)", path.display()));
    let gone: Vec<&str> = want.lines().filter(|l| !have.contains(l)).collect();
    assert!(
        gone.is_empty(),
        "the library ABI changed but SDFC_ABI_VERSION is still {version}: bump it and record tests/abi/v{}.0.txt\nchanged or removed:\n{}",
        version + 1,
        gone.join("\n")
    );
    let recorded: std::collections::BTreeSet<&str> = want.lines().collect();
    let added: Vec<&str> = got.lines().filter(|l| !recorded.contains(l)).collect();
    assert!(
        added.is_empty(),
        "the library ABI gained names after v{version}.{minor} was recorded: bump SDFC_ABI_MINOR to {} and record them (SDFC_BLESS=1):\n{}",
        minor + 1,
        added.join("\n")
    );
}
