//! Bounds on what a URDF and its meshes may ask of the parsers, checked before they run: the
//! XML parsers behind urdf-rs (serde-xml-rs) and mesh-loader's COLLADA reader recurse once per
//! nesting level, and mesh-loader reserves memory from a file's `count` attributes and indexes
//! by its numbers without checking them.
//!
//! Measured before these checks: a URDF or a COLLADA file nested 20,000 deep aborted the
//! process with a stack overflow; a 1 KB DAE declaring 4e9 elements asked for 16 GB; a DAE
//! index out of range panicked inside the loader; a 2 GB sparse STL was read whole before it
//! was rejected; `robot check` on a 60,000-link chain overflowed the stack.

use std::collections::HashMap;

use crate::robot::{RobotError, UrdfProblem};

/// Largest URDF read (bytes). Real descriptions are 10–500 KB (a Panda's is 13 KB).
pub const MAX_URDF_BYTES: u64 = 64 * 1024 * 1024;
/// Deepest XML nesting accepted in a URDF or a COLLADA mesh. A URDF nests 4–6 levels; CAD
/// exports nest COLLADA nodes a few dozen deep. 20,000 levels overflowed the parsers' stacks;
/// 256 leaves them under 1 % of a thread's stack.
pub const MAX_XML_DEPTH: usize = 256;
/// Most links (and most joints) in one URDF. A humanoid with hands has about 100; a
/// 60,000-link chain is no robot, and its tree walks would take the stack or the terminal.
pub const MAX_LINKS: usize = 10_000;
/// Largest mesh file loaded (bytes). Robot meshes are 10 KB – 30 MB; every mesh is read into
/// memory whole by the loader.
pub const MAX_MESH_BYTES: u64 = 256 * 1024 * 1024;

/// What a URDF or a COLLADA mesh asks beyond this module's bounds, or a COLLADA file that is
/// not XML; the element and the numbers at fault are named.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum XmlLimitError {
    /// Elements nested deeper than [`MAX_XML_DEPTH`].
    #[error("its XML nests more than {limit} levels deep (the limit)")]
    TooDeep {
        /// The limit passed ([`MAX_XML_DEPTH`]).
        limit: usize,
    },
    /// A COLLADA document that is not well-formed XML.
    #[error(transparent)]
    Xml(#[from] roxmltree::Error),
    /// A `count` attribute larger than the file could hold, which the loader would reserve
    /// memory for.
    #[error("<{element}> declares count=\"{count}\", more than a {file_bytes}-byte file can hold")]
    Count {
        /// The element's tag (`float_array`, `triangles`, …).
        element: String,
        /// The `count` it declares.
        count: u64,
        /// The file's size (bytes).
        file_bytes: u64,
    },
    /// A primitive's index past the items of the source it indexes.
    #[error("<{element}> index {index} is out of range for '{input}', which has {items} items")]
    Index {
        /// The primitive's tag (`triangles`, `polylist`, …).
        element: String,
        /// The index found in its `<p>`.
        index: u64,
        /// The input's `source` reference (`#positions`).
        input: String,
        /// The items that source holds.
        items: u64,
    },
}

/// Checks that `text` nests its elements at most [`MAX_XML_DEPTH`] deep, with a streaming
/// reader (quick-xml: no recursion, no tree) before any tree-building parser sees it —
/// roxmltree included, which overflowed a test thread's stack at 100,000 levels. Malformed
/// XML passes here: the real parser reports it with a line number.
pub(super) fn check_xml_depth(text: &str) -> Result<(), XmlLimitError> {
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().check_end_names = false;
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(_)) => {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(XmlLimitError::TooDeep {
                        limit: MAX_XML_DEPTH,
                    });
                }
            }
            Ok(quick_xml::events::Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(quick_xml::events::Event::Eof) | Err(_) => return Ok(()),
            Ok(_) => {}
        }
    }
}

/// A COLLADA document's numbers checked against what the loader does with them: nesting,
/// element counts (it reserves memory from them) and indices (it indexes without checking).
pub(super) fn check_collada(text: &str) -> Result<(), XmlLimitError> {
    check_xml_depth(text)?;
    let doc = roxmltree::Document::parse(text)?;
    let len = text.len() as u64;
    for node in doc.descendants().filter(|n| n.is_element()) {
        let Some(count) = node.attribute("count").and_then(|c| c.parse::<u64>().ok()) else {
            continue;
        };
        // Every counted item takes at least a digit and a separator of the file's text; a
        // primitive takes several indices, one per input of each of its vertices.
        let per_item = primitive_vertices(node.tag_name().name()) * stride(node) * 2;
        if count.saturating_mul(per_item) > len {
            return Err(XmlLimitError::Count {
                element: node.tag_name().name().to_string(),
                count,
                file_bytes: len,
            });
        }
    }
    check_indices(&doc)
}

/// Indices per primitive the loader reserves for (1 for arrays and polygons of any size).
fn primitive_vertices(tag: &str) -> u64 {
    match tag {
        "triangles" => 3,
        "lines" => 2,
        _ => 1,
    }
}

/// Indices per vertex of a primitive: one more than its inputs' largest offset.
fn stride(node: roxmltree::Node) -> u64 {
    node.children()
        .filter(|c| c.has_tag_name("input"))
        .filter_map(|c| c.attribute("offset")?.parse::<u64>().ok())
        .max()
        .map_or(1, |o| o.saturating_add(1))
}

/// Every index in a primitive's `<p>` is below the count of the source it indexes.
fn check_indices(doc: &roxmltree::Document) -> Result<(), XmlLimitError> {
    let by_id: HashMap<&str, roxmltree::Node> = doc
        .descendants()
        .filter_map(|n| Some((n.attribute("id")?, n)))
        .collect();
    // The number of items a source (or a <vertices> naming its POSITION source) holds.
    let items = |reference: &str| -> Option<u64> {
        let mut node = *by_id.get(reference.strip_prefix('#')?)?;
        if node.has_tag_name("vertices") {
            let position = node
                .children()
                .find(|c| c.has_tag_name("input") && c.attribute("semantic") == Some("POSITION"))?;
            node = *by_id.get(position.attribute("source")?.strip_prefix('#')?)?;
        }
        node.descendants()
            .find(|c| c.has_tag_name("accessor"))?
            .attribute("count")?
            .parse()
            .ok()
    };
    for prim in doc
        .descendants()
        .filter(|n| n.children().any(|c| c.has_tag_name("p")))
    {
        let stride = stride(prim) as usize;
        let bounds: Vec<(usize, u64, &str)> = prim
            .children()
            .filter(|c| c.has_tag_name("input"))
            .filter_map(|c| {
                let offset = c.attribute("offset")?.parse().ok()?;
                Some((
                    offset,
                    items(c.attribute("source")?)?,
                    c.attribute("source")?,
                ))
            })
            .collect();
        for p in prim.children().filter(|c| c.has_tag_name("p")) {
            let text = p.text().unwrap_or("");
            for (k, index) in text.split_ascii_whitespace().enumerate() {
                let Ok(index) = index.parse::<u64>() else {
                    continue;
                };
                for &(offset, count, source) in &bounds {
                    if k % stride == offset && index >= count {
                        return Err(XmlLimitError::Index {
                            element: prim.tag_name().name().to_string(),
                            index,
                            input: source.to_string(),
                            items: count,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

const URDF_JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Well-formedness, size, nesting and joint types, checked on the raw XML so the message can
/// carry a line number and the joint's name (urdf-rs's serde errors name neither), and so
/// urdf-rs's recursive parser is never handed more nesting than [`MAX_XML_DEPTH`].
pub(super) fn precheck_xml(xml: &str, origin: &str) -> Result<(), RobotError> {
    let invalid = |problem: UrdfProblem| RobotError::Urdf {
        origin: origin.to_string(),
        problem,
    };
    if xml.len() as u64 > MAX_URDF_BYTES {
        return Err(invalid(UrdfProblem::TooBig {
            size: xml.len() as u64,
            limit: MAX_URDF_BYTES,
        }));
    }
    check_xml_depth(xml).map_err(|source| RobotError::Limit {
        origin: origin.to_string(),
        source,
    })?;
    let doc = roxmltree::Document::parse(xml).map_err(|source| RobotError::Xml {
        origin: origin.to_string(),
        source,
    })?;
    let root = doc.root_element();
    for tag in ["link", "joint"] {
        let n = root.children().filter(|c| c.has_tag_name(tag)).count();
        if n > MAX_LINKS {
            return Err(invalid(UrdfProblem::TooMany {
                tag,
                count: n,
                limit: MAX_LINKS,
            }));
        }
    }
    if root.tag_name().name() != "robot" {
        return Err(invalid(UrdfProblem::Root {
            found: root.tag_name().name().to_string(),
        }));
    }
    for joint in root.children().filter(|n| n.has_tag_name("joint")) {
        let name = joint.attribute("name").unwrap_or("<unnamed>");
        let kind = joint.attribute("type").unwrap_or("");
        if !URDF_JOINT_TYPES.contains(&kind) {
            let pos = doc.text_pos_at(joint.range().start);
            return Err(RobotError::UnknownJointType {
                origin: format!("{origin}:{}", pos.row),
                joint: name.to_string(),
                kind: kind.to_string(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(depth: usize) -> String {
        format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth))
    }

    #[test]
    fn depth_is_checked_without_recursion() {
        assert_eq!(check_xml_depth(&nested(MAX_XML_DEPTH)), Ok(()));
        assert!(check_xml_depth(&nested(MAX_XML_DEPTH + 1)).is_err());
        // Self-closing elements, comments and CDATA do not nest.
        let flat = "<r><!-- <a> --><![CDATA[<b>]]><c/><c/></r>".repeat(1000);
        assert_eq!(check_xml_depth(&flat), Ok(()));
        // Far past any stack: a test thread's 2 MiB once overflowed in roxmltree at 100,000.
        let deep = nested(1_000_000);
        let nests = |e: XmlLimitError| e.to_string().contains("nests");
        assert!(nests(check_xml_depth(&deep).unwrap_err()));
        assert!(nests(check_collada(&deep).unwrap_err()));
    }

    const TRIANGLE: &str = r##"<COLLADA><library_geometries><geometry id="g"><mesh>
        <source id="pos"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
          <technique_common><accessor source="#pa" count="3" stride="3"/></technique_common>
        </source>
        <vertices id="v"><input semantic="POSITION" source="#pos"/></vertices>
        <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 INDEX</p></triangles>
        </mesh></geometry></library_geometries></COLLADA>"##;

    #[test]
    fn collada_counts_and_indices_are_held_to_the_file() {
        assert_eq!(check_collada(&TRIANGLE.replace("INDEX", "2")), Ok(()));
        let out_of_range = check_collada(&TRIANGLE.replace("INDEX", "99999"))
            .unwrap_err()
            .to_string();
        assert!(
            out_of_range.contains("99999") && out_of_range.contains("3 items"),
            "{out_of_range}"
        );
        let bomb = TRIANGLE
            .replace("INDEX", "2")
            .replace(r#"count="9""#, r#"count="4000000000""#);
        let bomb = check_collada(&bomb).unwrap_err();
        assert!(
            matches!(
                bomb,
                XmlLimitError::Count {
                    count: 4_000_000_000,
                    ..
                }
            ),
            "{bomb}"
        );
    }
}
