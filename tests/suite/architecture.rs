//! The import map of `src/lib.rs` holds: data flows one way, and a stage of the library
//! imports only the stages listed before it (or before it on its own line of the list). The
//! list is read from `lib.rs`'s module doc, so the map and the check cannot drift apart; the
//! imports are read from the source text (`crate::stage` paths, braced groups included).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The stages in the order `lib.rs`'s module doc lists them: each `//! - ` bullet holds one or
/// more ``[`stage`]`` links (continuation lines included).
fn stage_order() -> Vec<String> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let mut order = Vec::new();
    let mut in_list = false;
    for line in lib.lines().take_while(|l| l.starts_with("//!")) {
        let text = line.trim_start_matches("//!").trim_start();
        if text.starts_with("- ") {
            in_list = true;
        } else if text.is_empty() {
            in_list = false;
        }
        if !in_list {
            continue;
        }
        // Only the names a bullet introduces: `[`stage`] —` or `[`stage`] and …`; links to
        // items inside a stage (`[`geometry::Pose`]`) are not stages.
        let mut rest = text;
        while let Some(at) = rest.find("[`") {
            let after = &rest[at + 2..];
            let Some(end) = after.find("`]") else { break };
            let name = &after[..end];
            if !name.contains("::") && !order.iter().any(|n| n == name) {
                order.push(name.to_string());
            }
            rest = &after[end + 2..];
        }
    }
    order
}

/// The stages a piece of source text names through `crate::`.
fn imported_stages(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b}`: the first segment of each item at the group's top level.
            let mut depth = 0;
            let mut item_start = true;
            for (i, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        rest = &group[i..];
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && (c.is_ascii_alphabetic() || c == '_') => {
                        item_start = false;
                        found.push(ident_at(&group[i..]));
                    }
                    _ => {}
                }
            }
        } else {
            found.push(ident_at(rest));
        }
    }
    found
}

fn ident_at(text: &str) -> String {
    text.chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// Every `.rs` file of a stage: `src/stage.rs` and everything under `src/stage/`.
fn stage_files(stage: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let single = src().join(format!("{stage}.rs"));
    if single.is_file() {
        files.push(single);
    }
    let mut dirs = vec![src().join(stage)];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn the_map_lists_every_module_of_the_library() {
    let order = stage_order();
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let declared: Vec<String> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod "))
        .map(|l| l.trim_end_matches(';').to_string())
        .collect();
    assert!(declared.len() >= 10, "lib.rs declares {declared:?}");
    let mut missing: Vec<&String> = declared.iter().filter(|m| !order.contains(m)).collect();
    missing.sort();
    assert!(
        missing.is_empty(),
        "lib.rs's map does not list {missing:?} (it lists {order:?})"
    );
    let unknown: Vec<&String> = order.iter().filter(|m| !declared.contains(m)).collect();
    assert!(
        unknown.is_empty(),
        "the map lists {unknown:?}, no such module"
    );
}

#[test]
fn every_stage_imports_only_the_stages_before_it() {
    let order = stage_order();
    let rank: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, s)| (s.as_str(), i))
        .collect();
    let mut against = Vec::new();
    for (i, stage) in order.iter().enumerate() {
        let files = stage_files(stage);
        assert!(!files.is_empty(), "{stage}: no source files");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                if line.trim_start().starts_with("//") {
                    continue;
                }
                for imported in imported_stages(line) {
                    if let Some(&j) = rank.get(imported.as_str())
                        && j > i
                    {
                        let shown = file.strip_prefix(src()).unwrap().display().to_string();
                        against.push(format!("src/{shown}:{}: {stage} imports {imported}", n + 1));
                    }
                }
            }
        }
    }
    assert!(
        against.is_empty(),
        "imports against the flow of lib.rs's map ({order:?}):\n{}",
        against.join("\n")
    );
}

#[test]
fn the_import_reader_sees_groups_and_paths() {
    // The checker itself, on text with a known answer: it would pass vacuously if it read none.
    assert_eq!(
        imported_stages("use crate::{glove::GloveSample, estimate::{A, B}, world};"),
        ["glove", "estimate", "world"]
    );
    assert_eq!(
        imported_stages("let p: crate::geometry::Pose = x; crate::files::f()"),
        ["geometry", "files"]
    );
    let order = stage_order();
    assert_eq!(order.first().map(String::as_str), Some("geometry"));
    let at = |s: &str| order.iter().position(|o| o == s).unwrap();
    assert!(at("glove") < at("serial") && at("robot") < at("world") && at("world") < at("session"));
}

/// The `pub mod NAME;` declarations in `file` whose module is a single file (a leaf, not a
/// folder with curated re-exports of its own).
fn public_leaves(file: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let dir = if file.file_name().is_some_and(|n| n == "mod.rs") {
        file.parent().unwrap().to_path_buf()
    } else {
        file.with_extension("")
    };
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("pub mod ")?.strip_suffix(';'))
        .filter(|name| !dir.join(name).is_dir())
        .map(String::from)
        .collect()
}

#[test]
fn a_stage_offers_its_api_by_re_export_with_its_files_private() {
    // Inside a stage, a file is a private part; the stage (or a sub-folder of it) re-exports
    // what it offers, so a newcomer reads the API at the stage and a part can move freely.
    let mut public = Vec::new();
    for stage in stage_order() {
        for file in stage_files(&stage) {
            for leaf in public_leaves(&file) {
                public.push(format!("{}: pub mod {leaf}", file.display()));
            }
        }
    }
    assert!(public.is_empty(), "public file modules: {public:#?}");
    // The check itself, on a stage file known to declare private parts and a public folder.
    let session = src().join("session/mod.rs");
    let text = std::fs::read_to_string(&session).unwrap();
    assert!(text.contains("mod pipeline;") && text.contains("pub mod input;"));
    assert!(public_leaves(&session).is_empty());
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("mod.rs"),
        "pub mod leaf;\npub mod folder;\n",
    )
    .unwrap();
    std::fs::create_dir(dir.path().join("folder")).unwrap();
    assert_eq!(public_leaves(&dir.path().join("mod.rs")), ["leaf"]);
}
