//! The `spinal` binary: runs the CLI on a thread with a generous stack (deeply nested input is
//! rejected by limits long before that stack matters) and exits with its code.

fn main() {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    // `spinal view`'s window needs this, the main thread.
    if args.get(1).is_some_and(|a| a == "view") {
        std::process::exit(spinal_cli::view_main_thread(args));
    }
    let worker = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            // Not locked for the whole run: other threads (a simulation's physics or video
            // thread, a panic message) may write to stderr too, and would wait forever.
            spinal_cli::run(args, &mut std::io::stdout(), &mut std::io::stderr())
        });
    let code = match worker.map(|h| h.join()) {
        Ok(Ok(code)) => code,
        _ => {
            eprintln!("error: internal compiler error (please report it with the input file)");
            101
        }
    };
    std::process::exit(code);
}
