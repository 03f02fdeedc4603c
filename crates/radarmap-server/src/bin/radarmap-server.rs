//! `radarmap-server`: the Lambda sensor server (see [`radarmap_server::cli`] for its options).

fn main() {
    std::process::exit(radarmap_server::cli::run(std::env::args_os()));
}
