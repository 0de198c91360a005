//! Every conformance scene without imports compiles to WGSL that naga accepts.

use sdfc_elaborate::{NoImports, elaborate};
use sdfc_syntax::FileId;

#[test]
fn conformance_scenes_pass_naga() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/conformance");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "sdf") || path.to_string_lossy().contains("11_import") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap_or_else(|| panic!("{path:?} does not compile"));
        if let Err(e) = sdfc_wgsl::compile_compute(&scene, &sdfc_ir::SceneInfo::of(&scene)) {
            panic!("{path:?}: {e:?}");
        }
        n += 1;
    }
    assert_eq!(n, 14);
}

/// Every primitive and blend of the registries, with its default or smallest valid arguments,
/// alone and in a culled union, compiles to WGSL that naga accepts: a helper that does not
/// validate fails here, before any GPU test.
#[test]
fn every_registered_primitive_and_blend_passes_naga() {
    use sdfc_ir::builtins::{ArgTy, Default};
    for def in sdfc_ir::prim::ALL {
        let args: Vec<String> = def
            .params
            .iter()
            .filter(|p| p.default == Default::Required)
            .map(|p| match p.ty {
                ArgTy::Vec3 => "[0.5, 0.6, 0.7]".to_string(),
                ArgTy::Vec2 => "[0.5, 0.6]".to_string(),
                _ => "0.4".to_string(),
            })
            .collect();
        let lift = if def.profile { ".extrude(0.5)" } else { "" };
        let call = format!("{}({}){lift}", def.name, args.join(", "));
        let many = if def.cullable { format!("for i in 0..80 {{ {call}.translate([i, 0, 0]).rotate([0, i, 0]) }}") } else { String::new() };
        let src = format!("scene {{ {call} {many} }}");
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap_or_else(|| panic!("{src} does not compile"));
        let scene = sdfc_ir::opt::optimize(&scene, sdfc_ir::opt::OptLevel::O2);
        let info = sdfc_ir::SceneInfo::of(&scene);
        if let Err(e) = sdfc_wgsl::check(sdfc_wgsl::emit::emit_render(&scene, &info).0) {
            panic!("{src}: {e:?}");
        }
        if def.cullable {
            assert!(scene.nodes.iter().any(|n| matches!(n.kind, sdfc_ir::NodeKind::Culled { .. })), "{}: -O2 culls it", def.name);
        }
    }
    for b in sdfc_ir::blend::BLENDS {
        let src = format!("scene {{ union({}: 0.2) {{ sphere(1) box(1) }} }}", b.name);
        let scene = elaborate(FileId(0), &src, &mut NoImports).scene.unwrap_or_else(|| panic!("{src} does not compile"));
        if let Err(e) = sdfc_wgsl::compile_compute(&scene, &sdfc_ir::SceneInfo::of(&scene)) {
            panic!("{src}: {e:?}");
        }
    }
}

/// Hit functions are chunked like distance functions: a union of many children with different
/// materials gets chained `sdfc_h<N>_<k>` chunks, none longer than a chunk's worth of children.
#[test]
fn hit_functions_are_chunked() {
    let src = "scene { for i in 0..100 { sphere(0.3).translate([i, 0, 0]).color([fract(i * 0.37), 0.5, 0.5]) } }";
    let scene = elaborate(FileId(0), src, &mut NoImports).scene.unwrap();
    let info = sdfc_ir::SceneInfo::of(&scene);
    let wgsl = sdfc_wgsl::emit_library(&scene, &info).text;
    sdfc_wgsl::validate(&wgsl).unwrap();
    let root = scene.root.0;
    assert!(wgsl.contains(&format!("fn sdfc_h{root}_1(")) && wgsl.contains(&format!("fn sdfc_h{root}_3(")), "no hit chunks");
    for f in wgsl.split("\nfn ").skip(1).filter(|f| f.starts_with("sdfc_h") || f.starts_with("sdfc_d")) {
        let statements = f.lines().take_while(|l| *l != "}").count();
        assert!(statements <= 4 * sdfc_wgsl::emit::CHUNK + 8, "a function of {statements} lines:\n{}", &f[..f.len().min(200)]);
    }
}

/// Imports and meshes read beside the importing file, as `sdfc` reads them.
struct DirLoader {
    dirs: Vec<std::path::PathBuf>,
}

impl sdfc_elaborate::SourceLoader for DirLoader {
    fn load(&mut self, from: FileId, path: &str) -> Result<(FileId, String), String> {
        let file = self.dirs[from.0 as usize].join(path);
        let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        self.dirs.push(file.parent().unwrap().to_path_buf());
        Ok((FileId(self.dirs.len() as u32 - 1), text))
    }

    fn load_mesh(&mut self, from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::ImportedMesh>, String> {
        let file = self.dirs[from.0 as usize].join(path);
        sdfc_mesh::read::imported_mesh(path, &std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?)
    }

    fn load_field(&mut self, from: FileId, path: &str) -> Result<std::sync::Arc<sdfc_ir::imported::field::ImportedField>, String> {
        let file = self.dirs[from.0 as usize].join(path);
        let bytes = std::fs::read(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        sdfc_3mf::read::level_set(&bytes, path).map(std::sync::Arc::new).map_err(|e| e.0)
    }
}

/// The preview's shader validates for every example (with its imports and meshes).
#[test]
fn the_preview_shader_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "sdf") {
            continue;
        }
        let src = std::fs::read_to_string(&path).unwrap();
        let mut loader = DirLoader { dirs: vec![dir.clone()] };
        let scene = elaborate(FileId(0), &src, &mut loader).scene.unwrap_or_else(|| panic!("{path:?}"));
        let scene = sdfc_ir::opt::optimize(&scene, sdfc_ir::opt::OptLevel::O2);
        sdfc_wgsl::check(sdfc_wgsl::emit::emit_preview(&scene, &sdfc_ir::SceneInfo::of(&scene)))
            .unwrap_or_else(|e| panic!("{path:?}: {e:?}"));
    }
}
