//! The 3MF container: a zip holding `[Content_Types].xml`, `_rels/.rels` (whose 3D model
//! relationship names the root model part) and the model, `3D/3dmodel.model`.

use crate::{Error, err};
use std::io::{Cursor, Read, Write};

/// The root model part's name in the packages sdfc writes.
pub const MODEL_PART: &str = "3D/3dmodel.model";
/// The relationship type of a package's 3D model.
const MODEL_RELATIONSHIP: &str = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel";
/// The most bytes a model part may inflate to: a bad archive that inflates without end is
/// refused, not followed.
pub const MAX_MODEL_BYTES: u64 = 1 << 31;

const CONTENT_TYPES: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"#;

/// A package holding `model` (the XML text of the root model).
pub fn package(model: &str) -> Vec<u8> {
    let rels = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n <Relationship Target=\"/{MODEL_PART}\" Id=\"rel0\" Type=\"{MODEL_RELATIONSHIP}\"/>\n</Relationships>\n"
    );
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, text) in [("[Content_Types].xml", CONTENT_TYPES), ("_rels/.rels", rels.as_str()), (MODEL_PART, model)] {
        // Writing to memory fails only on an internal error of the zip writer.
        zip.start_file(name, options).expect("a zip entry in memory");
        zip.write_all(text.as_bytes()).expect("a zip entry in memory");
    }
    zip.finish().expect("a zip in memory").into_inner()
}

/// The root model's XML text of a package.
pub fn model_text(bytes: &[u8]) -> Result<String, Error> {
    let mut zip = match zip::ZipArchive::new(Cursor::new(bytes)) {
        Ok(z) => z,
        Err(e) => return err(format!("this is not a 3MF package: not a readable zip archive ({e})")),
    };
    // The root model is the target of the package's 3D model relationship.
    let rels =
        read_part(&mut zip, "_rels/.rels")?.ok_or_else(|| Error("the package has no _rels/.rels, so no model is named in it".into()))?;
    let doc = roxmltree::Document::parse(&rels).map_err(|e| Error(format!("_rels/.rels is not well-formed XML: {e}")))?;
    let target = doc
        .descendants()
        .filter(|n| n.has_tag_name("Relationship"))
        .find(|n| n.attribute("Type") == Some(MODEL_RELATIONSHIP))
        .and_then(|n| n.attribute("Target"))
        .ok_or_else(|| Error("_rels/.rels has no 3D model relationship".into()))?;
    let name = target.trim_start_matches('/');
    read_part(&mut zip, name)?.ok_or_else(|| Error(format!("the package names its model {target}, which it does not hold")))
}

fn read_part(zip: &mut zip::ZipArchive<Cursor<&[u8]>>, name: &str) -> Result<Option<String>, Error> {
    let entry = match zip.by_name(name) {
        Ok(e) => e,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return err(format!("{name} cannot be read from the package: {e}")),
    };
    let mut bytes = vec![];
    if let Err(e) = entry.take(MAX_MODEL_BYTES + 1).read_to_end(&mut bytes) {
        return err(format!("{name} cannot be read from the package: {e}"));
    }
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return err(format!("{name} inflates to more than {} bytes", MAX_MODEL_BYTES));
    }
    String::from_utf8(bytes).map(Some).map_err(|_| Error(format!("{name} is not UTF-8 text")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_package_holds_its_model() {
        let bytes = package("<model/>");
        assert_eq!(model_text(&bytes).unwrap(), "<model/>");
        assert!(model_text(b"not a zip").unwrap_err().0.contains("not a readable zip"));
    }
}
