//! Text → AST: limits on the input, the pest parse, syntax errors in the user's terms, and includes.

use super::ast::{Ast, Expr, Statement};
use super::build::{inner, Builder};
use super::diagnostics::{Code, Diagnostic};
use super::grammar::{Rule, SdpdParser};
use super::source::{FileId, Sources, Span};
use super::units;
use pest::Parser;
use std::path::{Path, PathBuf};

/// Largest scenario file accepted, in bytes. Scenario files are small; this bounds memory and time.
pub const MAX_FILE_BYTES: usize = 1 << 20;
/// Deepest nesting of brackets and blocks accepted.
pub const MAX_NESTING: usize = 48;
/// Deepest chain of includes accepted.
pub const MAX_INCLUDE_DEPTH: usize = 16;

/// Parses one text (and the files it includes) into an AST. `origin` is the path the text came from,
/// used to resolve includes; `None` resolves them against the current directory.
pub fn parse_text(
    sources: &mut Sources,
    name: &str,
    text: &str,
    origin: Option<&Path>,
) -> Result<Ast, Vec<Diagnostic>> {
    set_limits();
    let file = sources.add(name, text);
    let mut stack = origin.map(|p| vec![canonical(p)]).unwrap_or_default();
    let mut diags = Vec::new();
    let ast = parse_main(sources, file, origin, &mut stack, &mut diags);
    match ast {
        Some(ast) if diags.is_empty() => Ok(ast),
        _ => Err(diags),
    }
}

/// Reads a file as UTF-8 text within the size limit.
/// On failure, the catalogue code (`IncludeNotFound` for an unreadable file, `NotUtf8`) and the message.
pub fn read_source(path: &Path) -> Result<String, (Code, String)> {
    let bytes =
        std::fs::read(path).map_err(|e| (Code::IncludeNotFound, format!("cannot read {}: {e}", path.display())))?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        (Code::NotUtf8, format!("{} is not UTF-8 text (invalid byte at offset {at})", path.display()))
    })
}

/// Parses the value of `--set NAME=VALUE` as an expression.
pub fn parse_set_value(sources: &mut Sources, name: &str, text: &str) -> Result<Expr, Diagnostic> {
    set_limits();
    let file = sources.add(format!("--set {name}"), text);
    if let Some(d) = check_limits(file, text) {
        return Err(d);
    }
    match SdpdParser::parse(Rule::set_value, text) {
        Ok(mut pairs) => {
            let top = pairs.next().expect("grammar: set_value");
            let e = top.into_inner().next().expect("grammar: expr");
            Ok(Builder { file }.expr(e))
        }
        Err(e) => Err(syntax_error(file, text, e)),
    }
}

fn set_limits() {
    // Bounds the work pest does on adversarial input (deep backtracking), so no input can hang it.
    pest::set_call_limit(std::num::NonZeroUsize::new(20_000_000));
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

fn parse_main(
    sources: &mut Sources,
    file: FileId,
    origin: Option<&Path>,
    stack: &mut Vec<PathBuf>,
    diags: &mut Vec<Diagnostic>,
) -> Option<Ast> {
    let text = sources.get(file)?.text.clone();
    if let Some(d) = check_limits(file, &text) {
        diags.push(d);
        return None;
    }
    let pairs = match SdpdParser::parse(Rule::file, &text) {
        Ok(p) => p,
        Err(e) => {
            diags.push(syntax_error(file, &text, e));
            return None;
        }
    };
    let b = Builder { file };
    let mut name = String::new();
    let mut name_span = Span::new(file, 0, 0);
    let mut statements = Vec::new();
    let top = pairs.into_iter().next()?;
    for p in top.into_inner() {
        match p.as_rule() {
            Rule::include => {
                let it = to_item(&b, p);
                expand(sources, it, origin, stack, &mut statements, diags);
            }
            Rule::scenario => {
                let mut it = inner(p);
                let (n, s) = b.string(it.next()?);
                name = n;
                name_span = s;
                for st in it {
                    let st = to_item(&b, st);
                    expand(sources, st, origin, stack, &mut statements, diags);
                }
            }
            _ => {}
        }
    }
    Some(Ast { name, name_span, statements })
}

/// A statement, or an include still to be expanded.
enum Item {
    Statement(Statement),
    Include { path: String, span: Span },
}

fn to_item(b: &Builder, p: pest::iterators::Pair<Rule>) -> Item {
    if p.as_rule() != Rule::include {
        return Item::Statement(b.statement(p));
    }
    let span = Span::new(b.file, p.as_span().start(), p.as_span().end());
    let path = inner(p).next().map(|s| b.string(s).0).unwrap_or_default();
    Item::Include { path, span }
}

/// Appends a statement, or the statements of an included file in its place.
fn expand(
    sources: &mut Sources,
    item: Item,
    origin: Option<&Path>,
    stack: &mut Vec<PathBuf>,
    out: &mut Vec<Statement>,
    diags: &mut Vec<Diagnostic>,
) {
    let inc_path;
    let inc_span;
    match item {
        Item::Statement(st) => {
            out.push(st);
            return;
        }
        Item::Include { path, span } => {
            inc_path = path;
            inc_span = span;
        }
    }
    let base = origin.and_then(Path::parent).map(Path::to_path_buf).unwrap_or_default();
    let path = base.join(&inc_path);
    let canon = canonical(&path);
    if stack.contains(&canon) {
        diags.push(
            Diagnostic::error(
                Code::IncludeCycle,
                inc_span,
                format!("`{}` includes itself", inc_path),
                "this include closes a cycle",
            )
            .with_help("move the shared definitions into a file that includes nothing that includes it"),
        );
        return;
    }
    if stack.len() >= MAX_INCLUDE_DEPTH {
        diags.push(
            Diagnostic::error(Code::TooDeep, inc_span, "includes are nested too deeply", "one include too many")
                .with_help(format!("at most {MAX_INCLUDE_DEPTH} levels of include are allowed")),
        );
        return;
    }
    let text = match read_source(&path) {
        Ok(t) => t,
        Err((code, e)) => {
            diags.push(
                Diagnostic::error(code, inc_span, e, "included here")
                    .with_help("include paths are relative to the file that includes them"),
            );
            return;
        }
    };
    let file = sources.add(path.display().to_string(), text.as_str());
    if let Some(d) = check_limits(file, &text) {
        diags.push(d);
        return;
    }
    let pairs = match SdpdParser::parse(Rule::library, &text) {
        Ok(p) => p,
        Err(e) => {
            diags.push(syntax_error(file, &text, e));
            return;
        }
    };
    stack.push(canon);
    let b = Builder { file };
    if let Some(top) = pairs.into_iter().next() {
        for p in top.into_inner() {
            if p.as_rule() == Rule::EOI {
                continue;
            }
            let st = to_item(&b, p);
            expand(sources, st, Some(&path), stack, out, diags);
        }
    }
    stack.pop();
}

/// Size and nesting limits, checked before pest sees the text (pest recurses on nesting).
fn check_limits(file: FileId, text: &str) -> Option<Diagnostic> {
    if text.len() > MAX_FILE_BYTES {
        return Some(
            Diagnostic::error(
                Code::TooLarge,
                Span::new(file, 0, 0),
                format!("the file is {} bytes, more than the {} a scenario may have", text.len(), MAX_FILE_BYTES),
                "file starts here",
            )
            .with_help(
                "a scenario describes geometry with shapes, not particle lists; split shared parts with `include`",
            ),
        );
    }
    let mut depth = 0usize;
    for (i, c) in brackets(text) {
        if c == '(' || c == '{' {
            depth += 1;
            if depth > MAX_NESTING {
                return Some(
                    Diagnostic::error(
                        Code::TooDeep,
                        Span::new(file, i, i + 1),
                        format!("brackets are nested more than {MAX_NESTING} deep"),
                        "too deep here",
                    )
                    .with_help("flatten the expression with `let` bindings"),
                );
            }
        } else {
            depth = depth.saturating_sub(1);
        }
    }
    None
}

/// The brackets `( ) { }` of a text with their byte offsets, skipping comments and strings.
fn brackets(text: &str) -> impl Iterator<Item = (usize, char)> + '_ {
    let (mut in_comment, mut in_string) = (false, false);
    text.char_indices().filter(move |&(_, c)| {
        match c {
            '\n' => {
                in_comment = false;
                in_string = false;
            }
            _ if in_comment => {}
            '"' => in_string = !in_string,
            _ if in_string => {}
            '#' => in_comment = true,
            '(' | ')' | '{' | '}' => return true,
            _ => {}
        }
        false
    })
}

/// What a grammar rule is called in an error message.
fn rule_name(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::EOI => "end of file",
        Rule::file | Rule::scenario => "`scenario \"name\" { ... }`",
        Rule::include => "`include \"file\"`",
        Rule::library => "a statement",
        Rule::let_stmt
        | Rule::space
        | Rule::particles
        | Rule::phase
        | Rule::fill
        | Rule::wall
        | Rule::inlet
        | Rule::outlet
        | Rule::body_force
        | Rule::surface_tension
        | Rule::thermal
        | Rule::run
        | Rule::output
        | Rule::reference
        | Rule::expect => "a statement (let, space, particles, phase, fill, wall, inlet, outlet, body_force, surface_tension, thermal, run, output, reference, expect)",
        Rule::bound => "a bound (`error < 0.5 %`)",
        Rule::measure => "a measure such as `error`",
        Rule::window => "`always` or `from TIME`",
        Rule::completes => "`completes`",
        Rule::stops_with => "`stops_with CODE`",
        Rule::code => "a diagnostic code such as `sdpd::run::non_finite`",
        Rule::matches => "`matches \"FILE\"`",
        Rule::quick => "`quick { ... }`",
        Rule::quick_let => "`NAME = VALUE`",
        Rule::dimension => "`2d` or `3d`",
        Rule::periodic => "`periodic`",
        Rule::eos => "`eos`",
        Rule::stop_if => "`stop_if`",
        Rule::fixed_step => "`time_step fixed VALUE`",
        Rule::cmp => "a comparison (<, <=, >, >=)",
        Rule::profile => "`profile`",
        Rule::probe => "`probe`",
        Rule::report => "`report`",
        Rule::plot => "`plot`",
        Rule::quantity => "a quantity such as `u.x`",
        Rule::setting => "a setting (`name value`)",
        Rule::contact_angle | Rule::kw_contact_angle => "`contact_angle PHASE PHASE ANGLE`",
        Rule::shape
        | Rule::box_shape
        | Rule::circle
        | Rule::sphere
        | Rule::polygon
        | Rule::half_space
        | Rule::everywhere
        | Rule::union
        | Rule::difference => "a shape (box, circle, sphere, polygon, below, above, everywhere, union, difference)",
        Rule::kw_below | Rule::kw_above => "`below` or `above`",
        Rule::axis => "an axis (x, y or z)",
        Rule::expr | Rule::quantity_lit | Rule::tuple | Rule::name | Rule::number | Rule::neg => "a value",
        Rule::call => "a function call such as `sqrt(x)`",
        Rule::add | Rule::sub | Rule::mul | Rule::div | Rule::pow => "an operator",
        Rule::unit | Rule::unit_factor | Rule::unit_symbol | Rule::unit_op | Rule::unit_power => "a unit",
        Rule::string | Rule::string_inner => "a quoted string",
        Rule::ident => "a name",
        _ => return None,
    })
}

/// A pest error as a diagnostic: what was found, what was expected, and a hint where one is known.
pub fn syntax_error(file: FileId, text: &str, e: pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    }
    .min(text.len());
    let (expected, call_limit) = match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<&str> = positives.iter().filter_map(|r| rule_name(*r)).collect();
            names.sort_unstable();
            names.dedup();
            (names, false)
        }
        pest::error::ErrorVariant::CustomError { message } => (vec![], message.contains("call limit")),
    };
    let token = token_at(text, pos);
    let span = Span::new(file, pos, pos + token.len());
    if call_limit {
        return Diagnostic::error(Code::TooDeep, span, "the input is too convoluted to parse", "parsing gave up here")
            .with_help("simplify the expression, or split it with `let` bindings");
    }
    if let Some(d) = unknown_unit(file, text, pos) {
        return d;
    }
    let found = if token.is_empty() { "end of file".to_string() } else { format!("`{token}`") };
    let expected_text = match expected.len() {
        0 => "something else".to_string(),
        1 => expected[0].to_string(),
        n => format!("{} or {}", expected[..n - 1].join(", "), expected[n - 1]),
    };
    let mut d =
        Diagnostic::error(Code::Syntax, span, format!("unexpected {found}"), format!("expected {expected_text}"));
    // An unclosed block surfaces as an error on a later line: point at where it opened.
    if let Some(open) = innermost_open_brace(text, pos) {
        let line_of = |p: usize| text[..p].matches('\n').count();
        if open.1 >= 2 && line_of(open.0) < line_of(pos) {
            return d
                .with_label(Span::new(file, open.0, open.0 + 1), "this block is still open")
                .with_help("is a `}` missing before this point?");
        }
    }
    d = d.with_help(if token == "}" || token.is_empty() {
        "a block or expression is unfinished just before this point".to_string()
    } else if expected.iter().any(|e| e.starts_with("a statement")) {
        "each statement starts with a keyword; see the language reference in scenarios/README.md".to_string()
    } else {
        "see the language reference in scenarios/README.md".to_string()
    });
    d
}

/// The innermost `{` still open at `pos` and the nesting depth there (comments and strings skipped).
fn innermost_open_brace(text: &str, pos: usize) -> Option<(usize, usize)> {
    let mut stack = Vec::new();
    for (i, c) in brackets(&text[..pos]) {
        match c {
            '{' => stack.push(i),
            '}' => {
                stack.pop();
            }
            _ => {}
        }
    }
    stack.last().map(|&i| (i, stack.len()))
}

/// The word or symbol at a byte offset (at most 24 bytes).
fn token_at(text: &str, pos: usize) -> &str {
    let rest = &text[pos..];
    let end = rest
        .char_indices()
        .find(|(i, c)| c.is_whitespace() || (*i > 0 && !(c.is_alphanumeric() || *c == '_' || *c == '.')))
        .map(|(i, _)| i)
        .unwrap_or(rest.len());
    let end = if end == 0 { rest.chars().next().map(char::len_utf8).unwrap_or(0) } else { end };
    let mut cut = end.min(24);
    while !rest.is_char_boundary(cut) {
        cut -= 1;
    }
    &rest[..cut]
}

/// A number followed by a word that is no unit (`1e-3 Pas`) makes the parse fail a few tokens later;
/// say what is really wrong.
fn unknown_unit(file: FileId, text: &str, pos: usize) -> Option<Diagnostic> {
    let words = words_before(text, pos, 4);
    for pair in words.windows(2) {
        let (num, (ws, we, w)) = (&pair[0].2, pair[1]);
        let is_number =
            num.chars().next().is_some_and(|c| c.is_ascii_digit() || c == '.') && num.parse::<f64>().is_ok();
        let is_word = w.chars().next().is_some_and(|c| c.is_alphabetic());
        if is_number && is_word && units::lookup(w).is_none() {
            if let Some(c) = super::diagnostics::closest(w, units::COMMON_SYMBOLS.iter().copied()) {
                return Some(
                    Diagnostic::error(
                        Code::UnknownUnit,
                        Span::new(file, ws, we),
                        format!("`{w}` is not a unit"),
                        "unknown unit",
                    )
                    .with_help(format!(
                        "did you mean `{c}`? Units are SI symbols with prefixes, joined by * and /, \
                         such as m, mm, um, s, kg, K, Pa, N, J, m/s^2, Pa*s, kg/m^3, N/m"
                    )),
                );
            }
        }
    }
    None
}

/// Up to `n` whitespace-separated words ending before `pos` (plus the word at `pos`), with offsets.
fn words_before(text: &str, pos: usize, n: usize) -> Vec<(usize, usize, &str)> {
    let mut end = text[pos..].find(char::is_whitespace).map(|i| pos + i).unwrap_or(text.len());
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    while out.len() < n + 1 {
        while end > 0 && bytes[end - 1].is_ascii_whitespace() {
            end -= 1;
        }
        if end == 0 {
            break;
        }
        let mut start = end;
        while start > 0 && !bytes[start - 1].is_ascii_whitespace() {
            start -= 1;
        }
        if text.is_char_boundary(start) && text.is_char_boundary(end) {
            out.push((start, end, &text[start..end]));
        }
        end = start;
    }
    out.reverse();
    out
}
