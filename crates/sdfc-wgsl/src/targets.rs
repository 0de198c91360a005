//! Other shading languages from the validated module, through naga's back ends.

use naga::valid::{Capabilities, ValidationFlags, Validator};

fn info(module: &naga::Module) -> Result<naga::valid::ModuleInfo, String> {
    Validator::new(ValidationFlags::all(), Capabilities::empty()).validate(module).map_err(|e| format!("{e:?}"))
}

pub fn to_spirv(module: &naga::Module) -> Result<Vec<u8>, String> {
    let info = info(module)?;
    let words =
        naga::back::spv::write_vec(module, &info, &naga::back::spv::Options::default(), None).map_err(|e| format!("SPIR-V: {e}"))?;
    Ok(words.iter().flat_map(|w| w.to_le_bytes()).collect())
}

/// GLSL ES 3.10 (compute needs 3.10) for one entry point.
pub fn to_glsl(module: &naga::Module, stage: naga::ShaderStage, entry: &str) -> Result<String, String> {
    let info = info(module)?;
    // GLSL ES 3.00 has no storage buffers: a module that reads one (the compute tracer, a
    // library compiled with a cull binding) needs 3.10.
    let storage = module.global_variables.iter().any(|(_, g)| matches!(g.space, naga::AddressSpace::Storage { .. }));
    let version = match stage {
        naga::ShaderStage::Compute => naga::back::glsl::Version::Embedded { version: 310, is_webgl: false },
        _ if storage => naga::back::glsl::Version::Embedded { version: 310, is_webgl: false },
        _ => naga::back::glsl::Version::Embedded { version: 300, is_webgl: false },
    };
    let options = naga::back::glsl::Options { version, ..Default::default() };
    let pipeline = naga::back::glsl::PipelineOptions { shader_stage: stage, entry_point: entry.to_string(), multiview: None };
    let mut out = String::new();
    let mut w = naga::back::glsl::Writer::new(&mut out, module, &info, &options, &pipeline, naga::proc::BoundsCheckPolicies::default())
        .map_err(|e| format!("GLSL: {e}"))?;
    w.write().map_err(|e| format!("GLSL: {e}"))?;
    Ok(out)
}

pub fn to_msl(module: &naga::Module) -> Result<String, String> {
    let info = info(module)?;
    let (text, _) =
        naga::back::msl::write_string(module, &info, &Default::default(), &Default::default()).map_err(|e| format!("MSL: {e}"))?;
    Ok(text)
}

pub fn to_hlsl(module: &naga::Module) -> Result<String, String> {
    let info = info(module)?;
    let mut out = String::new();
    let options = naga::back::hlsl::Options::default();
    let pipeline = naga::back::hlsl::PipelineOptions::default();
    let mut w = naga::back::hlsl::Writer::new(&mut out, &options, &pipeline);
    w.write(module, &info, None).map_err(|e| format!("HLSL: {e}"))?;
    Ok(out)
}

/// Turns naga's GLSL for the Shadertoy entry point (a fragment `main` reading one uniform block
/// with `resolution` and `time`) into a `mainImage` using Shadertoy's own uniforms.
pub fn shadertoy_from_glsl(glsl: &str) -> String {
    let mut out = String::new();
    let mut uniform_var = None;
    let mut out_var = None;
    let mut lines = glsl.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim();
        if t.starts_with("#version") || t.starts_with("precision ") {
            continue;
        }
        // `uniform Block_0Fragment { Struct _group_0_binding_0_fs; };`
        if t.starts_with("uniform ") && t.ends_with('{') {
            for inner in lines.by_ref() {
                let it = inner.trim();
                if it.starts_with('}') {
                    break;
                }
                if let Some(name) = it.split_whitespace().nth(1) {
                    uniform_var = Some(name.trim_end_matches(';').to_string());
                }
            }
            continue;
        }
        if t.starts_with("uniform ") || t.starts_with("layout(std140) uniform ") {
            // Single-line form: `layout(std140) uniform Block { Struct name; };`.
            if let Some(start) = t.find('{') {
                let inner = &t[start + 1..t.rfind('}').unwrap_or(t.len())];
                if let Some(name) = inner.split_whitespace().nth(1) {
                    uniform_var = Some(name.trim_end_matches(';').to_string());
                }
            }
            continue;
        }
        if t.starts_with("layout(location = 0) out ") {
            out_var = t.trim_end_matches(';').split_whitespace().last().map(str::to_string);
            continue;
        }
        if t == "void main() {" {
            out.push_str("void mainImage(out vec4 fragColor, in vec2 fragCoord) {\n");
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    let mut out = out.replace("gl_FragCoord", "vec4(fragCoord, 0.0, 1.0)");
    if let Some(u) = uniform_var {
        out = out.replace(&format!("{u}.resolution"), "iResolution").replace(&format!("{u}.time"), "iTime");
    }
    if let Some(o) = out_var {
        out = out.replace(&format!("{o} = "), "fragColor = ");
    }
    // naga ends `main` with an empty `return;` after writing the output; that is fine in mainImage.
    out
}
