//! The scene's manifest (`sdfc compile --emit manifest`): everything a host needs to drive the
//! emitted WGSL without reading it, as JSON: the ABI version, the inputs struct, the params
//! (defaults, ranges, where each is packed), the materials by id and name, the lights, the camera,
//! the bounds and the standalone flavour's uniform layout, the last read off naga's layout of
//! the validated module (the authority the GPU follows), not written out by hand.
//!
//! Values that vary at run time are given at time 0 with the params at their defaults, marked
//! `"varies": true`; textured materials (expressions of `p`) are marked `"textured": true`.

use crate::flavour::{Flavour, apply_prefix};
use crate::{ABI_MINOR, ABI_VERSION, CompileError};
use sdfc_ir::shading::LightKind;
use sdfc_ir::{Scene, SceneInfo};
use serde_json::{Value, json};

/// The manifest's format: `sdfc-manifest/1`; fields are only added within a version.
pub const FORMAT: &str = "sdfc-manifest/1";

pub fn manifest(scene: &Scene, info: &SceneInfo, prefix: &str, group: u32, binding: u32) -> Result<Value, CompileError> {
    let camel = {
        let mut c = prefix.chars();
        c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
    };
    let params = scene.params.clone();
    let defaults = scene.default_params();
    let ex = &scene.exprs;
    let varies = |e: sdfc_ir::ExprId| ex.as_const(e).is_none();

    let params_json: Vec<Value> = params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (v, c) = crate::abi::param_slot(i);
            let component = ["x", "y", "z", "w"][c];
            json!({
                "name": p.name, "default": p.default, "min": p.min, "max": p.max,
                "inputs_field": format!("param_{}", p.name),
                "uniform": { "array": "params", "index": v, "component": component },
            })
        })
        .collect();
    let mut inputs = vec![json!({ "name": "time", "type": "f32" })];
    inputs.extend(params.iter().map(|p| json!({ "name": format!("param_{}", p.name), "type": "f32" })));

    let materials: Vec<Value> = scene
        .materials
        .iter()
        .enumerate()
        .map(|(id, m)| {
            let at = scene.material_at(sdfc_ir::MaterialId(id as u32), [0.0; 3], 0.0, &defaults);
            json!({
                "id": id, "name": m.name,
                "color": at.color, "roughness": at.roughness, "metallic": at.metallic, "emission": at.emission,
                "varies": m.as_constant(ex).is_none(), "textured": m.uses_point(ex),
            })
        })
        .collect();
    let lights: Vec<Value> = scene
        .lights
        .iter()
        .zip(scene.lights_at(0.0, &defaults))
        .map(|(l, at)| {
            let (kind, key) = match l.kind {
                LightKind::Directional(_) => ("directional", "direction"),
                LightKind::Point(_) => ("point", "position"),
            };
            let mut o = json!({ "kind": kind, "radiance": at.radiance, "shadow": l.shadow, "varies": l.moves(ex) });
            o[key] = json!(at.vector);
            o["color"] =
                json!(l.color.map(|e| ex.as_const(e).unwrap_or(f64::NAN)).map(|c| if c.is_nan() { Value::Null } else { json!(c) }));
            o["intensity"] = ex.as_const(l.intensity).map_or(Value::Null, |c| json!(c));
            o
        })
        .collect();
    let view = scene.default_view();
    let (forward, right, up) = view.basis();
    let camera = json!({
        "position": view.position, "target": view.target, "up": view.up, "fov_degrees": view.fov,
        "tan_half_fov": view.tan_half_fov(), "forward": forward, "right": right, "true_up": up,
        "varies": scene.camera.moves(ex) || [scene.camera.fov].iter().any(|e| varies(*e)),
    });
    let bounds = info.root_bounds(scene).map_or(Value::Null, |b| json!({ "min": b.min, "max": b.max }));
    let r = &scene.render;
    let render = json!({
        "width": r.width, "height": r.height, "samples": r.samples, "max_steps": r.max_steps,
        "max_distance": r.max_distance, "epsilon": r.epsilon, "background": r.background, "ao": r.ao, "fog": r.fog,
    });

    Ok(json!({
        "format": FORMAT,
        "sdfc_version": env!("CARGO_PKG_VERSION"),
        "abi": { "version": ABI_VERSION, "minor": ABI_MINOR },
        "prefix": prefix,
        "inputs": { "struct": format!("{camel}Inputs"), "fields": inputs },
        "params": params_json,
        "materials": materials,
        "lights": lights,
        "camera": camera,
        "bounds": bounds,
        "lipschitz": info.step_divisor(scene),
        "uses_time": scene.uses_time,
        "normals": normals_json(info.normals(scene)),
        "sky": scene.sky.is_some(),
        "render": render,
        "uniforms": { "standalone": standalone_layout(scene, info, prefix, &camel, group, binding)? },
    }))
}

/// How `sdfc_normal` takes the normal: `{"method": "analytic"}`, or `"differences"` and why.
fn normals_json(normals: &sdfc_ir::normals::Normals) -> Value {
    match normals {
        sdfc_ir::normals::Normals::Analytic(_) => json!({ "method": normals.method() }),
        sdfc_ir::normals::Normals::Differences(why) => json!({ "method": normals.method(), "why": why }),
    }
}

/// The standalone flavour's uniform struct as naga lays it out.
fn standalone_layout(scene: &Scene, info: &SceneInfo, prefix: &str, camel: &str, group: u32, binding: u32) -> Result<Value, CompileError> {
    let wgsl = apply_prefix(&crate::flavour::wgsl_module(scene, info, Flavour::Standalone { group, binding }, None).0, prefix);
    let (_, module) = crate::check(wgsl)?;
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("a validated module has a layout");
    let name = format!("{camel}Uniforms");
    let (handle, ty) =
        module.types.iter().find(|(_, t)| t.name.as_deref() == Some(name.as_str())).expect("the standalone flavour declares its uniforms");
    let naga::TypeInner::Struct { members, span } = &ty.inner else { unreachable!("the uniforms are a struct") };
    let fields: Vec<Value> = members
        .iter()
        .map(|m| {
            let size = layouter[m.ty].size;
            let ty = match &module.types[m.ty].inner {
                naga::TypeInner::Scalar(s) if s.kind == naga::ScalarKind::Uint => "u32".to_string(),
                naga::TypeInner::Scalar(_) => "f32".to_string(),
                naga::TypeInner::Vector { size, .. } => format!("vec{}<f32>", *size as u8),
                naga::TypeInner::Array { .. } => format!("array<vec4<f32>, {}>", crate::abi::param_vec4s(scene.params.len())),
                other => format!("{other:?}"),
            };
            json!({ "name": m.name, "type": ty, "offset": m.offset, "size": size })
        })
        .collect();
    Ok(json!({
        "struct": name, "group": group, "binding": binding,
        "size": span, "align": layouter[handle].alignment.round_up(1),
        "fields": fields,
    }))
}
