//! docs/cli.md is the command line as clap defines it: `catchbench help-markdown` writes
//! the page afresh from crates/cli's definitions, and it must be the committed file byte
//! for byte. The page is held against clap's own `--help` (every command it lists has a
//! section, every flag and argument of a command's help is in that section), and the
//! README's map of the commands must link every command the page has.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

fn repo_file(rel: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The binary's stdout for `args`, which must succeed.
fn catchbench(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_catchbench"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "catchbench {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The command the page's header says rewrites it (between the first pair of backticks).
fn regenerate_command(page: &str) -> &str {
    page.split('`').nth(3).unwrap_or("catchbench help-markdown")
}

#[test]
fn docs_cli_md_is_what_help_markdown_prints() {
    let generated = catchbench(&["help-markdown"]);
    let committed = repo_file("docs/cli.md");
    if generated == committed {
        return;
    }
    let (n, old, new) = committed
        .lines()
        .map(Some)
        .chain(std::iter::repeat(None))
        .zip(generated.lines().map(Some).chain(std::iter::repeat(None)))
        .enumerate()
        .map(|(i, (old, new))| (i + 1, old, new))
        .find(|(_, old, new)| old != new)
        .expect("the texts differ, so some line does");
    let shown =
        |line: Option<&str>| line.map_or("the end of the text".to_owned(), |l| format!("{l:?}"));
    panic!(
        "docs/cli.md is not the command line crates/cli defines (line {n}: the file has {}, \
         the flags give {}); regenerate it: {}",
        shown(old),
        shown(new),
        regenerate_command(&generated)
    );
}

/// The commands `catchbench --help` lists, without clap's own `help`.
fn commands_in_help() -> Vec<String> {
    let help = catchbench(&["--help"]);
    let list = help
        .split("Commands:\n")
        .nth(1)
        .expect("--help lists the commands");
    list.lines()
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_owned)
        .collect()
}

/// The flags (`--name`) and arguments (`<NAME>`) that `catchbench COMMAND -h` shows,
/// without `--help`.
fn items_in_help(command: &str) -> Vec<String> {
    let help = catchbench(&[command, "-h"]);
    help.lines()
        .map(str::trim_start)
        .filter_map(|l| {
            if l.starts_with('<') {
                l.split_whitespace().next()
            } else if l.starts_with('-') {
                l.split_whitespace().find(|w| w.starts_with("--"))
            } else {
                None
            }
        })
        .map(|w| w.trim_end_matches(',').to_owned())
        .filter(|w| w != "--help")
        .collect()
}

/// The text of the page's section `` ## `catchbench COMMAND` ``.
fn section<'a>(page: &'a str, command: &str) -> &'a str {
    let heading = format!("## `catchbench {command}`\n");
    let start = page
        .find(&heading)
        .unwrap_or_else(|| panic!("docs/cli.md has no section {heading:?}"));
    let rest = &page[start + heading.len()..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

#[test]
fn the_page_has_every_command_and_flag_that_clap_help_shows() {
    let page = catchbench(&["help-markdown"]);
    let commands = commands_in_help();
    assert!(commands.len() >= 13, "{commands:?}");
    for command in &commands {
        let text = section(&page, command);
        let items = items_in_help(command);
        assert!(!items.is_empty(), "`{command} -h` shows no flag");
        for item in items {
            assert!(
                text.contains(&format!("`{item}")),
                "docs/cli.md's `{command}` section lacks {item}"
            );
        }
    }
    assert!(
        !page.contains("help-markdown`\n"),
        "the hidden command is not on the page"
    );
}

#[test]
fn the_readme_links_every_command_of_the_page() {
    let page = repo_file("docs/cli.md");
    let readme = repo_file("README.md");
    let anchors: Vec<&str> = page
        .lines()
        .filter(|l| l.starts_with("| [`catchbench "))
        .filter_map(|l| l.split("](#").nth(1)?.split(')').next())
        .collect();
    assert_eq!(anchors.len(), commands_in_help().len(), "{anchors:?}");
    for anchor in anchors {
        assert!(
            readme.contains(&format!("docs/cli.md#{anchor})")),
            "README.md's map of the commands does not link docs/cli.md#{anchor}"
        );
    }
}
