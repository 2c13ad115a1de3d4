//! `terrabench` binary: parse, run, and report failure as one line on stderr.

use std::process::ExitCode;

use terrabench::printable::{printable, Printable};

fn main() -> ExitCode {
    let cli = match terrabench::Cli::parse_args(std::env::args_os()) {
        Ok(cli) => cli,
        // Help and version go to stdout as clap writes them.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // A usage error is one line too, like every other failure.
        Err(e) => {
            eprintln!("{}", printable(&one_line(&e.render().to_string())));
            return ExitCode::from(2);
        }
    };
    // No control sequence from the input reaches the terminal (`terrabench::printable`).
    let mut out = Printable::new(std::io::stdout().lock());
    let result = terrabench::run(cli, &mut out);
    drop(out);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` joins the context chain with ": " on one line.
            eprintln!("{}", printable(&format!("error: {e:#}")));
            ExitCode::FAILURE
        }
    }
}

/// clap's multi-line usage error as one line: its lines joined with "; " (with a space
/// after a line that ends in a colon, which introduces the next), without the "For more
/// information, try '--help'" hint.
fn one_line(text: &str) -> String {
    let mut line = String::new();
    for l in text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
    {
        if !line.is_empty() {
            line.push_str(if line.ends_with(':') { " " } else { "; " });
        }
        line.push_str(l);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn usage_errors_become_one_line() {
        let text = "error: the following required arguments were not provided:\n  --out <OUT>\n\n\
                    Usage: terrabench split --out <OUT> <DATASET>\n\n\
                    For more information, try '--help'.\n";
        assert_eq!(
            one_line(text),
            "error: the following required arguments were not provided: --out <OUT>; \
             Usage: terrabench split --out <OUT> <DATASET>"
        );
    }
}
