//! docs/cli.md: the command line as Markdown, written from clap's own definitions (every
//! visible command with its usage, arguments and flags, their help, defaults and possible
//! values), so that the reference cannot drift from the flags. `catchbench help-markdown`
//! prints it; tests/cli_doc.rs compares the committed file with that output.

use std::fmt::Write as _;

use clap::{Arg, Command};

/// The command that rewrites docs/cli.md, named on the page and in the test's failure.
const REGENERATE: &str = "cargo run -p catchbench -- help-markdown > docs/cli.md";

/// The whole page for `cmd`, the top-level command (built here, so that each
/// subcommand's usage carries its full name).
pub(crate) fn markdown(mut cmd: Command) -> String {
    cmd.build();
    let name = cmd.get_name().to_owned();
    let mut page = format!("# The `{name}` command line\n\n");
    let _ = writeln!(
        page,
        "<!-- Generated from the clap definitions in crates/cli by `{REGENERATE}`; \
         tests/cli_doc.rs fails when this file differs. Edit the doc comments there, not this file. -->\n"
    );
    push_paragraphs(&mut page, cmd.get_long_about().or(cmd.get_about()));
    let _ = writeln!(
        page,
        "Every command also takes `-h` (its help in short) and `--help` (in full, as here).\n"
    );
    let commands: Vec<&Command> = visible_subcommands(&cmd).collect();
    page.push_str("| command | what it does |\n|---|---|\n");
    for sub in &commands {
        let about = sub.get_about().map(ToString::to_string).unwrap_or_default();
        let _ = writeln!(
            page,
            "| [`{}`](#{}) | {} |",
            full_name(sub),
            anchor(&full_name(sub)),
            about.replace('|', "\\|")
        );
    }
    page.push('\n');
    push_paragraphs(
        &mut page,
        cmd.get_after_long_help().or(cmd.get_after_help()),
    );
    for sub in commands {
        push_command(&mut page, sub);
    }
    page
}

/// The subcommands a user is shown: neither hidden nor clap's own `help`.
fn visible_subcommands(cmd: &Command) -> impl Iterator<Item = &Command> {
    cmd.get_subcommands()
        .filter(|s| !s.is_hide_set() && s.get_name() != "help")
}

/// `catchbench throw`: the name the built command was given for its usage.
fn full_name(cmd: &Command) -> String {
    cmd.get_bin_name().unwrap_or(cmd.get_name()).to_owned()
}

/// The anchor GitHub gives the heading `` `NAME` ``: lower case, spaces as hyphens.
fn anchor(heading: &str) -> String {
    heading
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// One command's section: its help, its usage line, its arguments and its flags.
fn push_command(page: &mut String, cmd: &Command) {
    let _ = writeln!(page, "## `{}`\n", full_name(cmd));
    push_paragraphs(page, cmd.get_long_about().or(cmd.get_about()));
    let usage = cmd.clone().render_usage().to_string();
    let usage = usage.strip_prefix("Usage: ").unwrap_or(&usage);
    let _ = writeln!(page, "```text\n{usage}\n```\n");
    let shown: Vec<&Arg> = cmd
        .get_arguments()
        .filter(|a| !a.is_hide_set() && !is_generated(a))
        .collect();
    let (positionals, flags): (Vec<&Arg>, Vec<&Arg>) =
        shown.into_iter().partition(|a| a.is_positional());
    push_args(page, "Arguments", &positionals);
    push_args(page, "Options", &flags);
}

/// clap's own `--help` and `--version`, which every command has.
fn is_generated(arg: &Arg) -> bool {
    matches!(arg.get_id().as_str(), "help" | "version")
}

/// A list of arguments under a bold label, one item each.
fn push_args(page: &mut String, label: &str, args: &[&Arg]) {
    if args.is_empty() {
        return;
    }
    let _ = writeln!(page, "**{label}**\n");
    for arg in args {
        let _ = writeln!(page, "- {}", describe(arg));
    }
    page.push('\n');
}

/// `` `--seed <SEED>`: Seed of the throw. Default: `1`. ``, with a help text of several
/// paragraphs indented under its item.
fn describe(arg: &Arg) -> String {
    let mut text = format!("`{arg}`");
    if arg.is_required_set() && !arg.is_positional() {
        text.push_str(" (required)");
    }
    let help = arg
        .get_long_help()
        .or(arg.get_help())
        .map(ToString::to_string)
        .unwrap_or_default();
    if !help.trim().is_empty() {
        let _ = write!(text, ": {}", sentences(&help).replace("\n\n", "\n\n  "));
    }
    if arg.get_action().takes_values() {
        let values: Vec<String> = arg
            .get_possible_values()
            .iter()
            .filter(|v| !v.is_hide_set())
            .map(|v| format!("`{}`", v.get_name()))
            .collect();
        if !values.is_empty() {
            let _ = write!(text, " Values: {}.", values.join(", "));
        }
        let defaults: Vec<String> = arg
            .get_default_values()
            .iter()
            .map(|v| format!("`{}`", v.to_string_lossy()))
            .collect();
        if !defaults.is_empty() {
            let _ = write!(text, " Default: {}.", defaults.join(" "));
        }
    }
    text
}

/// A help text as Markdown paragraphs, followed by a blank line; nothing when absent.
fn push_paragraphs(page: &mut String, text: Option<&clap::builder::StyledStr>) {
    if let Some(text) = text {
        let text = text.to_string();
        if !text.trim().is_empty() {
            let _ = writeln!(page, "{}\n", sentences(&text));
        }
    }
}

/// A help text, trimmed, with the period back that clap drops from a one-sentence help
/// (text follows it on the page).
fn sentences(help: &str) -> String {
    let help = help.trim();
    if help.ends_with(['.', '!', '?', ':']) {
        help.to_owned()
    } else {
        format!("{help}.")
    }
}
