//! Puts the git revision the binary is built from into `SES_GIT_REVISION`, for
//! `ses --version`: the short commit id, `-dirty` when the work tree has changes, or
//! `unknown` outside a git checkout (a source archive, say).

use std::path::Path;
use std::process::Command;

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Rebuilt when HEAD moves: HEAD itself, and the branch file it names.
    let git = repo.join(".git");
    println!("cargo:rerun-if-changed={}", git.join("HEAD").display());
    if let Ok(head) = std::fs::read_to_string(git.join("HEAD"))
        && let Some(branch) = head.strip_prefix("ref: ")
    {
        println!("cargo:rerun-if-changed={}", git.join(branch.trim()).display());
    }
    println!("cargo:rerun-if-changed={}", git.join("index").display());
    let run = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .current_dir(&repo)
            .output()
            .ok()
            .filter(|out| out.status.success())
            .map(|out| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let revision = match run(&["rev-parse", "--short=12", "HEAD"]) {
        Some(commit) if !commit.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty { format!("{commit}-dirty") } else { commit }
        }
        _ => "unknown".to_owned(),
    };
    println!("cargo:rustc-env=SES_GIT_REVISION={revision}");
}
