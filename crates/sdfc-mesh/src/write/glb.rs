//! GLB: glTF 2.0 binary. One mesh with one primitive per material (the vertices each primitive
//! uses, with positions and normals), a PBR metallic-roughness material for each, one node, one
//! scene. Positions are in metres, Y up, as glTF wants and as sdfc's scenes are written.

use super::FileMaterial;
use super::material_name;
use crate::Mesh;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use std::borrow::Cow;
use std::collections::BTreeMap;

pub fn glb(mesh: &Mesh, materials: &[FileMaterial]) -> Vec<u8> {
    let mut root = json::Root {
        asset: json::Asset { generator: Some(format!("sdfc {}", env!("CARGO_PKG_VERSION"))), ..Default::default() },
        ..Default::default()
    };
    let mut bin: Vec<u8> = vec![];
    let buffer = json::Index::<json::Buffer>::new(0);
    let mut used: Vec<u32> = mesh.materials.iter().map(|m| m.0).collect();
    used.sort_unstable();
    used.dedup();
    let mut primitives = vec![];
    for &m in &used {
        // The vertices this material's triangles use, renumbered from 0.
        let mut map: BTreeMap<u32, u32> = BTreeMap::new();
        let mut indices: Vec<u32> = vec![];
        for (t, mat) in mesh.triangles.iter().zip(&mesh.materials) {
            if mat.0 == m {
                for &i in t {
                    let next = map.len() as u32;
                    indices.push(*map.entry(i).or_insert(next));
                }
            }
        }
        let mut order: Vec<(u32, u32)> = map.into_iter().map(|(old, new)| (new, old)).collect();
        order.sort_unstable();
        let pos: Vec<[f32; 3]> = order.iter().map(|&(_, i)| mesh.positions[i as usize].map(|x| x as f32)).collect();
        let nrm: Vec<[f32; 3]> = order.iter().map(|&(_, i)| mesh.normals[i as usize].map(|x| x as f32)).collect();
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let positions = push_view(
            &mut root,
            &mut bin,
            buffer,
            pos.iter().flatten().flat_map(|x| x.to_le_bytes()).collect(),
            json::buffer::Target::ArrayBuffer,
        );
        let normals = push_view(
            &mut root,
            &mut bin,
            buffer,
            nrm.iter().flatten().flat_map(|x| x.to_le_bytes()).collect(),
            json::buffer::Target::ArrayBuffer,
        );
        let index_view = push_view(
            &mut root,
            &mut bin,
            buffer,
            indices.iter().flat_map(|x| x.to_le_bytes()).collect(),
            json::buffer::Target::ElementArrayBuffer,
        );
        let accessor = |root: &mut json::Root, view, count: usize, ty, component, min: Option<json::Value>, max: Option<json::Value>| {
            root.push(json::Accessor {
                buffer_view: Some(view),
                byte_offset: Some(USize64(0)),
                count: USize64::from(count),
                component_type: Valid(json::accessor::GenericComponentType(component)),
                extensions: Default::default(),
                extras: Default::default(),
                type_: Valid(ty),
                min,
                max,
                name: None,
                normalized: false,
                sparse: None,
            })
        };
        let f32c = json::accessor::ComponentType::F32;
        let p_acc = accessor(
            &mut root,
            positions,
            pos.len(),
            json::accessor::Type::Vec3,
            f32c,
            Some(json::Value::from(lo.to_vec())),
            Some(json::Value::from(hi.to_vec())),
        );
        let n_acc = accessor(&mut root, normals, nrm.len(), json::accessor::Type::Vec3, f32c, None, None);
        let i_acc =
            accessor(&mut root, index_view, indices.len(), json::accessor::Type::Scalar, json::accessor::ComponentType::U32, None, None);
        let mat = materials.get(m as usize).cloned().unwrap_or_default();
        let material = root.push(json::Material {
            name: Some(material_name(materials, m)),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([
                    mat.values.color[0] as f32,
                    mat.values.color[1] as f32,
                    mat.values.color[2] as f32,
                    1.0,
                ]),
                metallic_factor: json::material::StrengthFactor(mat.values.metallic as f32),
                roughness_factor: json::material::StrengthFactor(mat.values.roughness as f32),
                ..Default::default()
            },
            emissive_factor: json::material::EmissiveFactor(mat.values.emission.map(|x| x.clamp(0.0, 1.0) as f32)),
            ..Default::default()
        });
        let mut attributes = BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), p_acc);
        attributes.insert(Valid(json::mesh::Semantic::Normals), n_acc);
        primitives.push(json::mesh::Primitive {
            attributes,
            extensions: Default::default(),
            extras: Default::default(),
            indices: Some(i_acc),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        });
    }
    root.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        uri: None,
    });
    let mesh_index = root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        name: Some("sdfc".into()),
        primitives,
        weights: None,
    });
    let node = root.push(json::Node { mesh: Some(mesh_index), ..Default::default() });
    let scene = root.push(json::Scene { extensions: Default::default(), extras: Default::default(), name: None, nodes: vec![node] });
    root.scene = Some(scene);
    let json_text = json::serialize::to_vec(&root).expect("glTF JSON serialises");
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: Cow::Owned(json_text),
        bin: Some(Cow::Owned(bin)),
    };
    glb.to_vec().expect("a GLB in memory")
}

/// Appends `bytes` (padded to 4) to the buffer as a new view.
fn push_view(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    buffer: json::Index<json::Buffer>,
    bytes: Vec<u8>,
    target: json::buffer::Target,
) -> json::Index<json::buffer::View> {
    let offset = bin.len();
    let len = bytes.len();
    bin.extend(bytes);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    root.push(json::buffer::View {
        buffer,
        byte_length: USize64::from(len),
        byte_offset: Some(USize64::from(offset)),
        byte_stride: None,
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        target: Some(Valid(target)),
    })
}
