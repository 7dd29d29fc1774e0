//! The documentation, checked against the program it describes: README.md and docs/*.md.
//!
//! - Every `glovetwin …` command line in a fenced code block (also as `cargo run --release --
//!   …`) names subcommands that exist (`glovetwin SUB [SUB2] --help` exits 0) and only flags
//!   that subcommand's `--help` lists.
//! - The README's command table lists every subcommand `glovetwin --help` has, and no other.
//! - The topic table of docs/recordings.md names the topics of `src/record/topics.rs`, with
//!   their schemas and encodings, both ways; a failure prints the table to paste.
//! - Every relative link points at a file inside the repository, and a `#heading` at a heading
//!   of the page it names.
//!
//! Each check also runs on a small broken page of its own, so a checker that finds nothing
//! fails too. A failure names the doc file and the line.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use glovetwin::record::{OPTIONAL_TOPICS, TOPICS};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every docs/*.md, as (path relative to the root, text).
fn doc_files() -> Vec<(String, String)> {
    let mut names = vec!["README.md".to_string()];
    let mut docs: Vec<String> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .map(|e| {
            e.expect("docs/ entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    docs.sort();
    names.extend(docs);
    names
        .into_iter()
        .map(|n| {
            let text =
                std::fs::read_to_string(root().join(&n)).unwrap_or_else(|e| panic!("{n}: {e}"));
            (n, text)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Commands in code blocks

/// One `glovetwin` command shown in a code block: where, and its words after the program.
#[derive(Debug)]
struct DocCommand {
    file: String,
    line: usize,
    text: String,
    words: Vec<String>,
}

/// The lines of `text` inside fenced code blocks, with their 1-based line numbers.
fn code_block_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fence: Option<&str> = None;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        match fence {
            None if t.starts_with("```") || t.starts_with("~~~") => fence = Some(&t[..3]),
            Some(f) if t.starts_with(f) => fence = None,
            Some(_) => out.push((i + 1, line)),
            None => {}
        }
    }
    out
}

/// `line` without a shell comment: from a `#` that starts a word to the end.
fn strip_comment(line: &str) -> &str {
    let mut prev_space = true;
    for (i, c) in line.char_indices() {
        if c == '#' && prev_space {
            return &line[..i];
        }
        prev_space = c.is_whitespace();
    }
    line
}

/// `cmd` up to the first shell operator outside brackets (` | `, `;`, `&&`, ` >`): a
/// synopsis's `[A | B]`, `(A | B)` and `FILE|DIR` are alternatives, not pipes, and its
/// `<NAME>` is no redirection.
fn first_command(cmd: &str) -> &str {
    let mut depth = 0i32;
    let bytes = cmd.as_bytes();
    for (i, &b) in bytes.iter().enumerate() {
        let after_space = i > 0 && bytes[i - 1].is_ascii_whitespace();
        match b {
            b'[' | b'(' => depth += 1,
            b']' | b')' => depth -= 1,
            b';' if depth <= 0 => return &cmd[..i],
            b'|' | b'>' if depth <= 0 && after_space => return &cmd[..i],
            b'&' if depth <= 0 && bytes.get(i + 1) == Some(&b'&') => return &cmd[..i],
            _ => {}
        }
    }
    cmd
}

/// The words after the program when `cmd` runs glovetwin (`glovetwin`, a path to it, or
/// `cargo run … -- ARGS`), else `None`. Leading `VAR=value` assignments are skipped.
fn glovetwin_words(cmd: &str) -> Option<Vec<String>> {
    let mut words: Vec<&str> = cmd.split_whitespace().collect();
    if words.first() == Some(&"$") {
        words.remove(0);
    }
    while let Some(w) = words.first() {
        let is_assignment = w.split_once('=').is_some_and(|(k, _)| {
            !k.is_empty() && k.chars().all(|c| c.is_ascii_uppercase() || c == '_')
        });
        if !is_assignment {
            break;
        }
        words.remove(0);
    }
    let program = *words.first()?;
    let rest: Vec<String> = if program == "glovetwin" || program.ends_with("/glovetwin") {
        words[1..].iter().map(|w| w.to_string()).collect()
    } else if program == "cargo" && words.get(1) == Some(&"run") {
        let dashes = words.iter().position(|w| *w == "--")?;
        if words[..dashes]
            .iter()
            .any(|w| *w == "--example" || *w == "--bin" || *w == "-p" || *w == "--package")
        {
            return None;
        }
        words[dashes + 1..].iter().map(|w| w.to_string()).collect()
    } else {
        return None;
    };
    Some(rest)
}

/// Every glovetwin command in the fenced code blocks of `text` (named `file`): `\`
/// continuations joined, and a synopsis's indented lines joined to the command above them.
fn doc_commands(file: &str, text: &str) -> Vec<DocCommand> {
    let mut out: Vec<DocCommand> = Vec::new();
    let mut pending: Option<(usize, String)> = None; // a line ending in `\`
    let mut last_was_command = false;
    let mut prev_line = 0;
    for (n, raw) in code_block_lines(text) {
        if n != prev_line + 1 {
            // A new code block: nothing continues across blocks.
            last_was_command = false;
            pending = None;
        }
        prev_line = n;
        let line = strip_comment(raw);
        let (start, mut joined) = match pending.take() {
            Some((start, so_far)) => (start, so_far + " " + line.trim()),
            None => (n, line.to_string()),
        };
        if joined.trim_end().ends_with('\\') {
            let cut = joined.trim_end().len() - 1;
            joined.truncate(cut);
            pending = Some((start, joined));
            continue;
        }
        if joined.trim().is_empty() {
            last_was_command = false;
            continue;
        }
        let indented = joined.starts_with(char::is_whitespace);
        let command = first_command(joined.trim());
        if let Some(words) = glovetwin_words(command) {
            out.push(DocCommand {
                file: file.to_string(),
                line: start,
                text: command.trim().to_string(),
                words,
            });
            last_was_command = true;
        } else if indented && last_was_command {
            // A synopsis's continuation line: `                 [--quiet] [--json]`.
            let cmd = out.last_mut().expect("a command before");
            cmd.text = format!("{} {}", cmd.text, command.trim());
            cmd.words
                .extend(command.split_whitespace().map(|w| w.to_string()));
        } else {
            last_was_command = false;
        }
    }
    out
}

/// The `--flags` a command line uses: `--name` at the start of a word or after `[`, `(` or `|`.
fn flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i + 2 < bytes.len() {
        let starts_word = i == 0 || matches!(bytes[i - 1], b' ' | b'\t' | b'[' | b'(' | b'|');
        if starts_word
            && bytes[i] == b'-'
            && bytes[i + 1] == b'-'
            && bytes[i + 2].is_ascii_alphanumeric()
        {
            let end = (i + 2..bytes.len())
                .find(|&j| !(bytes[j].is_ascii_alphanumeric() || bytes[j] == b'-'))
                .unwrap_or(bytes.len());
            out.insert(text[i..end].to_string());
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

/// Whether clap's `help` text lists `flag` as an option (`--flag` not followed by more name).
fn help_lists_flag(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(i, _)| {
        let before_ok = i == 0 || !help.as_bytes()[i - 1].is_ascii_alphanumeric();
        let after = help.as_bytes().get(i + flag.len());
        let after_ok = after.is_none_or(|b| !(b.is_ascii_alphanumeric() || *b == b'-'));
        before_ok && after_ok
    })
}

/// The subcommands under clap's `Commands:` heading, `help` left out.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// `glovetwin PATH… --help`, once per path: its output, or why it failed.
#[derive(Default)]
struct Helps(HashMap<Vec<String>, Result<String, String>>);

impl Helps {
    fn get(&mut self, path: &[String]) -> Result<String, String> {
        self.0
            .entry(path.to_vec())
            .or_insert_with(|| {
                let mut args: Vec<&str> = path.iter().map(String::as_str).collect();
                args.push("--help");
                let o = crate::common::glovetwin(&args);
                let out = String::from_utf8_lossy(&o.stdout).into_owned();
                if o.status.success() {
                    Ok(out)
                } else {
                    Err(format!(
                        "`glovetwin {}` exits {:?}: {}",
                        args.join(" "),
                        o.status.code(),
                        String::from_utf8_lossy(&o.stderr).trim()
                    ))
                }
            })
            .clone()
    }
}

/// What is wrong with `cmd`: an unknown subcommand, or flags its `--help` does not list.
fn check_command(cmd: &DocCommand, helps: &mut Helps) -> Option<String> {
    let mut path: Vec<String> = Vec::new();
    let help = loop {
        let help = match helps.get(&path) {
            Ok(h) => h,
            Err(e) => return Some(e),
        };
        let subs = subcommands(&help);
        if subs.is_empty() {
            break help;
        }
        match cmd.words.get(path.len()) {
            // `glovetwin --help`, `glovetwin robot --help`: options of the command group.
            None => break help,
            Some(w) if w.starts_with('-') => break help,
            Some(w) if subs.contains(w) => path.push(w.clone()),
            Some(w) => {
                let at = if path.is_empty() {
                    "glovetwin".to_string()
                } else {
                    format!("glovetwin {}", path.join(" "))
                };
                return Some(format!(
                    "`{w}` is not a subcommand of `{at}` (it has: {})",
                    subs.join(", ")
                ));
            }
        }
    };
    let unknown: Vec<String> = flags(&cmd.words.join(" "))
        .into_iter()
        .filter(|f| f != "--help" && !help_lists_flag(&help, f))
        .collect();
    (!unknown.is_empty()).then(|| {
        format!(
            "{} not in `glovetwin {} --help`",
            unknown.join(", "),
            path.join(" ")
        )
    })
}

/// Every failing command of `docs`, as `file:line: command: why`.
fn command_failures(docs: &[(String, String)], helps: &mut Helps) -> (usize, Vec<String>) {
    let mut count = 0;
    let mut failures = Vec::new();
    for (file, text) in docs {
        for cmd in doc_commands(file, text) {
            count += 1;
            if let Some(why) = check_command(&cmd, helps) {
                failures.push(format!("{}:{}: `{}`: {why}", cmd.file, cmd.line, cmd.text));
            }
        }
    }
    (count, failures)
}

#[test]
fn every_command_in_the_docs_names_real_subcommands_and_flags() {
    let mut helps = Helps::default();
    let (count, failures) = command_failures(&doc_files(), &mut helps);
    assert!(
        failures.is_empty(),
        "{} of {count} commands in the docs do not match the program:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The parser found the commands: the README shows three, the docs 26 more.
    assert!(
        count >= 25,
        "only {count} glovetwin commands found in the docs' code blocks"
    );
}

#[test]
fn the_command_check_catches_a_wrong_subcommand_a_wrong_flag_and_a_continued_line() {
    let page = "text\n\n```sh\n# a comment: glovetwin --bogus\n\
                glovetwin demo --seed 3          # fine\n\
                glovetwin robot chek URDF\n\
                cargo run --release -- replay FILE --frames DIR \\\n    --no-such-flag\n\
                glovetwin teleop --port P [--record FILE | --no-record]\n\
                \x20                [--not-a-teleop-flag]\n\
                glovetwin info F --json | head -c 10 --bytes\n\
                glovetwin eval FILE|DIR... [--plots DIR] [--nope]\n```\n";
    let mut helps = Helps::default();
    let (count, failures) = command_failures(&[("page.md".into(), page.into())], &mut helps);
    assert_eq!(count, 6, "{failures:?}");
    assert_eq!(failures.len(), 4, "{failures:#?}");
    assert!(
        failures[3].starts_with("page.md:12: ")
            && failures[3].ends_with("--nope not in `glovetwin eval --help`"),
        "{}",
        failures[3]
    );
    assert!(
        failures[0]
            .starts_with("page.md:6: `glovetwin robot chek URDF`: `chek` is not a subcommand"),
        "{}",
        failures[0]
    );
    assert!(
        failures[1].starts_with("page.md:7: ")
            && failures[1].ends_with("--no-such-flag not in `glovetwin replay --help`"),
        "{}",
        failures[1]
    );
    assert!(
        failures[2].starts_with("page.md:9: ")
            && failures[2].contains("--not-a-teleop-flag not in `glovetwin teleop --help`"),
        "{}",
        failures[2]
    );
}

/// Every leaf subcommand of the binary: `demo`, `robot check`, `glove estimate`, ….
fn all_subcommands(helps: &mut Helps) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut todo: Vec<Vec<String>> = vec![vec![]];
    while let Some(path) = todo.pop() {
        let help = helps.get(&path).unwrap_or_else(|e| panic!("{e}"));
        let subs = subcommands(&help);
        if subs.is_empty() {
            out.insert(path.join(" "));
        }
        for s in subs {
            let mut p = path.clone();
            p.push(s);
            todo.push(p);
        }
    }
    out
}

/// The commands the README's command table lists (its rows' first cell, `glovetwin …`).
fn readme_table_commands(readme: &str) -> BTreeSet<String> {
    readme
        .lines()
        .filter_map(|l| l.strip_prefix("| `glovetwin "))
        .filter_map(|l| l.split_once('`'))
        .map(|(cmd, _)| cmd.to_string())
        .collect()
}

#[test]
fn the_readme_command_table_lists_every_subcommand() {
    let mut helps = Helps::default();
    let program = all_subcommands(&mut helps);
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let table = readme_table_commands(&readme);
    let missing: Vec<_> = program.difference(&table).collect();
    let extra: Vec<_> = table.difference(&program).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "README.md's command table: missing {missing:?} (in `glovetwin --help`), \
         listing {extra:?} (no such subcommand)"
    );
}

// ---------------------------------------------------------------------------------------------
// The recordings topic table

/// The rows of the first table in `text` whose header starts `| topic | schema | encoding |`:
/// (line, topic, schema, encoding), backticks taken off.
fn topic_table(text: &str) -> Vec<(usize, String, String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let Some(head) = lines.iter().position(|l| {
        let cells: Vec<&str> = l.split('|').map(str::trim).collect();
        cells.get(1..4) == Some(&["topic", "schema", "encoding"][..])
    }) else {
        return Vec::new();
    };
    let cell = |s: &str| s.trim().trim_matches('`').to_string();
    lines
        .iter()
        .enumerate()
        .skip(head + 2) // the header and its `| --- |` line
        .take_while(|(_, l)| l.trim_start().starts_with('|'))
        .filter_map(|(i, l)| {
            let cells: Vec<&str> = l.split('|').collect();
            (cells.len() > 4).then(|| (i + 1, cell(cells[1]), cell(cells[2]), cell(cells[3])))
        })
        .collect()
}

/// What differs between the table in `text` (named `file`) and `src/record/topics.rs`.
fn topic_table_failures(file: &str, text: &str) -> Vec<String> {
    let declared: BTreeMap<&str, (&str, &str)> = TOPICS
        .iter()
        .chain(OPTIONAL_TOPICS)
        .map(|t| (t.name, (t.schema, t.encoding)))
        .collect();
    let rows = topic_table(text);
    if rows.is_empty() {
        return vec![format!("{file}: no `| topic | schema | encoding |` table")];
    }
    let mut failures = Vec::new();
    let mut documented = BTreeSet::new();
    for (line, topic, schema, encoding) in &rows {
        if !documented.insert(topic.as_str()) {
            failures.push(format!("{file}:{line}: `{topic}` is listed twice"));
        }
        match declared.get(topic.as_str()) {
            None => failures.push(format!(
                "{file}:{line}: `{topic}` is not a topic of src/record/topics.rs"
            )),
            Some(&(s, e)) if (s, e) != (schema.as_str(), encoding.as_str()) => failures.push(
                format!("{file}:{line}: `{topic}` is `{schema}` {encoding} here, `{s}` {e} in src/record/topics.rs"),
            ),
            Some(_) => {}
        }
    }
    for name in declared.keys() {
        if !documented.contains(name) {
            failures.push(format!(
                "{file}: `{name}` (src/record/topics.rs) is missing from the table"
            ));
        }
    }
    failures
}

/// The table as src/record/topics.rs declares it, to paste.
fn generated_topic_table() -> String {
    let mut out = String::from(
        "| topic | schema | encoding | rate | what |\n| --- | --- | --- | --- | --- |\n",
    );
    for t in TOPICS.iter().chain(OPTIONAL_TOPICS) {
        out += &format!(
            "| `{}` | `{}` | {} | {} | {} |\n",
            t.name, t.schema, t.encoding, t.rate, t.what
        );
    }
    out
}

#[test]
fn the_recordings_topic_table_matches_topics_rs_both_ways() {
    let file = "docs/recordings.md";
    let text = std::fs::read_to_string(root().join(file)).expect(file);
    let failures = topic_table_failures(file, &text);
    assert!(
        failures.is_empty(),
        "{}\n\nThe topics as src/record/topics.rs declares them (rate and what in its words):\n\n{}",
        failures.join("\n"),
        generated_topic_table()
    );
}

#[test]
fn the_topic_check_catches_a_missing_an_unknown_and_a_wrong_topic() {
    let mut page = String::from(
        "# T\n\n| topic | schema | encoding | rate | what |\n| --- | --- | --- | --- | --- |\n",
    );
    for t in TOPICS.iter().chain(OPTIONAL_TOPICS) {
        match t.name {
            "/grip" => continue,
            "/joints" => page += "| `/joints` | `glovetwin.JointState` | protobuf | x | y |\n",
            _ => {
                page += &format!(
                    "| `{}` | `{}` | {} | x | y |\n",
                    t.name, t.schema, t.encoding
                )
            }
        }
    }
    page += "| `/hand/velocity` | `glovetwin.Velocity` | json | x | y |\n\nAfter.\n";
    let failures = topic_table_failures("page.md", &page);
    assert_eq!(failures.len(), 3, "{failures:#?}");
    assert!(
        failures
            .iter()
            .any(|f| f.contains("`/joints` is `glovetwin.JointState` protobuf here"))
    );
    assert!(
        failures
            .iter()
            .any(|f| f.contains("`/hand/velocity` is not a topic"))
    );
    assert!(
        failures
            .iter()
            .any(|f| f.contains("`/grip` (src/record/topics.rs) is missing"))
    );
    // The generated table is itself a table that passes.
    let generated = format!("# T\n\n{}", generated_topic_table());
    assert_eq!(
        topic_table_failures("generated", &generated),
        Vec::<String>::new()
    );
}

// ---------------------------------------------------------------------------------------------
// Relative links

/// `line` with its inline code spans blanked out (a link inside backticks is not a link).
fn without_code_spans(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut in_code = false;
    for c in line.chars() {
        if c == '`' {
            in_code = !in_code;
            continue;
        }
        if !in_code {
            out.push(c);
        }
    }
    out
}

/// The link targets of `text` outside code: `[text](target)` and `![alt](target)`, with lines.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fence = false;
    for (i, raw) in text.lines().enumerate() {
        if raw.trim_start().starts_with("```") {
            fence = !fence;
            continue;
        }
        if fence {
            continue;
        }
        let line = without_code_spans(raw);
        let mut rest = line.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let end = after.find(')').unwrap_or(after.len());
            out.push((i + 1, after[..end].trim().to_string()));
            rest = &after[end..];
        }
    }
    out
}

/// GitHub's anchors for the headings of a Markdown page: lower case, punctuation dropped,
/// spaces as hyphens, `-1`, `-2` … on repeats.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = BTreeSet::new();
    let mut fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fence = !fence;
            continue;
        }
        let hashes = line.chars().take_while(|c| *c == '#').count();
        if fence || hashes == 0 || hashes > 6 || !line[hashes..].starts_with(' ') {
            continue;
        }
        let slug: String = line[hashes..]
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let n = seen.entry(slug.clone()).or_insert(0);
        out.insert(if *n == 0 {
            slug.clone()
        } else {
            format!("{slug}-{n}")
        });
        *n += 1;
    }
    out
}

/// Every relative link of `docs` that points at nothing: a missing file, a path outside the
/// repository, or a `#heading` the page does not have. Files are looked up under `root`.
fn link_failures(root: &Path, docs: &[(String, String)]) -> Vec<String> {
    let repo = root.canonicalize().expect("the repository root");
    let mut failures = Vec::new();
    for (file, text) in docs {
        let dir = Path::new(file).parent().unwrap_or(Path::new(""));
        for (line, target) in links(text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (path, fragment) = match target.split_once('#') {
                Some((p, f)) => (p, Some(f)),
                None => (target.as_str(), None),
            };
            if path.is_empty() {
                // A heading of this page.
                let fragment = fragment.unwrap_or_default();
                if !anchors(text).contains(fragment) {
                    failures.push(format!(
                        "{file}:{line}: ({target}): no heading #{fragment} here"
                    ));
                }
                continue;
            }
            let shown = dir.join(path);
            let Ok(resolved) = root.join(&shown).canonicalize() else {
                failures.push(format!(
                    "{file}:{line}: ({target}): {} does not exist",
                    shown.display()
                ));
                continue;
            };
            if !resolved.starts_with(&repo) {
                failures.push(format!(
                    "{file}:{line}: ({target}) points outside the repository"
                ));
                continue;
            }
            if let Some(fragment) = fragment {
                let page = std::fs::read_to_string(&resolved).unwrap_or_default();
                if resolved.extension().is_some_and(|e| e == "md")
                    && !anchors(&page).contains(fragment)
                {
                    failures.push(format!(
                        "{file}:{line}: ({target}): {} has no heading #{fragment}",
                        shown.display()
                    ));
                }
            }
        }
    }
    failures
}

#[test]
fn every_relative_link_in_the_docs_points_at_a_file_and_heading() {
    let docs = doc_files();
    let count: usize = docs.iter().map(|(_, t)| links(t).len()).sum();
    let failures = link_failures(root(), &docs);
    assert!(
        failures.is_empty(),
        "{} of {count} links in the docs point at nothing:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(count >= 100, "only {count} links found in the docs");
}

#[test]
fn the_link_check_catches_a_missing_file_a_missing_heading_and_a_way_out() {
    let page = "# Page\n\n## A `code` heading: yes\n\n\
                [ok](glove.md) [ok](../src/lib.rs) [ok](#a-code-heading-yes) [web](https://x.org/a)\n\
                [gone](nosuch.md) `[not a link](nosuch.md)`\n\
                [heading](glove.md#no-such-heading) [out](../..) [here](#nowhere)\n\
                ```\n[in code](nosuch.md)\n```\n";
    let failures = link_failures(root(), &[("docs/page.md".into(), page.into())]);
    assert_eq!(failures.len(), 4, "{failures:#?}");
    assert!(
        failures[0].starts_with("docs/page.md:6: (nosuch.md): docs/nosuch.md does not exist"),
        "{}",
        failures[0]
    );
    assert!(
        failures[1].starts_with("docs/page.md:7: (glove.md#no-such-heading)"),
        "{}",
        failures[1]
    );
    assert!(
        failures[2].contains("points outside the repository"),
        "{}",
        failures[2]
    );
    assert!(
        failures[3].starts_with("docs/page.md:7: (#nowhere): no heading"),
        "{}",
        failures[3]
    );
}
