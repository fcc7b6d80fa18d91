fn main() {
    std::process::exit(litmus::cli::main());
}
