//! The `granresp` command line (thin: parse, call the library, print).

mod cli;

fn main() {
    // First of all: a binary built for CPU features this CPU lacks would die of an illegal
    // instruction somewhere later; refuse with the list instead.
    let missing = granresp::cpu::missing_features();
    if !missing.is_empty() {
        eprintln!("granresp: error: {}", granresp::cpu::refusal(&missing));
        std::process::exit(2);
    }
    if let Err(e) = cli::run() {
        if let Some(i) = e.downcast_ref::<granresp::study::Interrupted>() {
            // One line that says how to go on.
            let resume = i.resume.clone().unwrap_or_else(|| {
                let args: Vec<String> = std::env::args().skip(1).collect();
                format!("granresp {}", args.join(" "))
            });
            eprintln!("granresp: interrupted; state saved in {}; resume with: {resume}", i.saved.display());
            std::process::exit(130);
        }
        // One line naming what is wrong; the chain is folded into it, each cause once.
        let msg = granresp::study::one_line(&e);
        eprintln!("granresp: error: {msg}");
        std::process::exit(2);
    }
}
