//! The checkpoint file of a mill run: a header that says what run it belongs to, and the
//! run's state as bytes (which [`super::run`] fills and reads back). The file is written
//! atomically (a temporary file, fsync, rename, fsync of the directory), so that a run
//! killed while writing leaves the previous checkpoint whole.
//!
//! Layout: the magic `BREAKAGE-CHECKPOINT\n`, the format version (u32, little endian), the
//! header's and the payload's lengths (u64 each), the SHA-256 of header and payload, then
//! the header (JSON: readable with `head -c`) and the payload (postcard).

use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 20] = b"BREAKAGE-CHECKPOINT\n";

/// The format this build writes and reads. Raise it whenever what a checkpoint holds
/// changes (a field of the solver's or the run's state).
pub const FORMAT: u32 = 2;

/// The checkpoint's name in a run's output directory.
pub const FILE: &str = "checkpoint.bin";

/// What run a checkpoint belongs to.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Header {
    /// The version of the program that wrote it.
    pub program: String,
    /// SHA-256 of the scene as run (its TOML), hex.
    pub scene_hash: String,
    /// The scene as run (TOML), so that `--restart DIR` needs nothing else.
    pub scene: String,
    /// Where the material came from (the built-in library or a VUMAT's path and symbol).
    pub library: String,
    /// The material's PROPS.
    pub props: Vec<f64>,
    /// Whether the run writes its pictures.
    pub pictures: bool,
    /// Simulated time (s) and steps at the checkpoint.
    pub time: f64,
    /// See `time`.
    pub steps: u64,
}

/// SHA-256 of `text`, hex.
pub fn hash(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes a checkpoint to `path` atomically.
pub fn write(path: &Path, header: &Header, payload: &[u8]) -> Result<(), String> {
    let head = serde_json::to_vec_pretty(header).map_err(|e| e.to_string())?;
    let mut sha = Sha256::new();
    sha.update(&head);
    sha.update(payload);
    let digest = sha.finalize();
    let tmp = temporary(path);
    let io = |e: std::io::Error| format!("cannot write the checkpoint {}: {e}", tmp.display());
    {
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(MAGIC).map_err(io)?;
        f.write_all(&FORMAT.to_le_bytes()).map_err(io)?;
        f.write_all(&(head.len() as u64).to_le_bytes())
            .map_err(io)?;
        f.write_all(&(payload.len() as u64).to_le_bytes())
            .map_err(io)?;
        f.write_all(&digest).map_err(io)?;
        f.write_all(&head).map_err(io)?;
        f.write_all(payload).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path)
        .map_err(|e| format!("cannot write the checkpoint {}: {e}", path.display()))?;
    // The rename itself is durable once the directory is synced.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// The temporary name a checkpoint is written under before it is renamed.
pub fn temporary(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// Reads a checkpoint: its header and payload, or why it cannot be used (not a checkpoint,
/// another format, truncated, altered).
pub fn read(path: &Path) -> Result<(Header, Vec<u8>), String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read the checkpoint {}: {e}", path.display()))?;
    let at = |what: &str| format!("the checkpoint {} is {what}", path.display());
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(at(
            "not a checkpoint of this program (no BREAKAGE-CHECKPOINT magic)",
        ));
    }
    let fixed = MAGIC.len() + 4 + 8 + 8 + 32;
    if bytes.len() < fixed {
        return Err(at("truncated (shorter than its fixed header)"));
    }
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().unwrap());
    let u64_at = |k: usize| u64::from_le_bytes(bytes[k..k + 8].try_into().unwrap());
    let format = u32_at(MAGIC.len());
    if format != FORMAT {
        return Err(at(&format!(
            "of format {format}; this build ({}) reads format {FORMAT} only",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let (nh, np) = (u64_at(MAGIC.len() + 4), u64_at(MAGIC.len() + 12));
    let total = (fixed as u64)
        .checked_add(nh)
        .and_then(|t| t.checked_add(np));
    match total {
        Some(t) if t == bytes.len() as u64 => {}
        Some(t) if t > bytes.len() as u64 => {
            return Err(at(&format!(
                "truncated: {} bytes of the {t} its header announces",
                bytes.len()
            )))
        }
        _ => return Err(at("corrupted: its lengths do not match the file")),
    }
    let digest = &bytes[fixed - 32..fixed];
    let (head, payload) = bytes[fixed..].split_at(nh as usize);
    let mut sha = Sha256::new();
    sha.update(head);
    sha.update(payload);
    if sha.finalize().as_slice() != digest {
        return Err(at("corrupted: its SHA-256 does not match its contents"));
    }
    let header: Header = serde_json::from_slice(head)
        .map_err(|e| at(&format!("corrupted: its header does not read ({e})")))?;
    Ok((header, payload.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            program: "test".into(),
            scene_hash: hash("a = 1\n"),
            scene: "a = 1\n".into(),
            library: "built-in".into(),
            props: vec![1.0, 2.0],
            pictures: true,
            time: 1e-3,
            steps: 7,
        }
    }

    #[test]
    fn a_checkpoint_reads_back_and_every_damage_is_named() {
        let dir = std::env::temp_dir().join(format!("ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(FILE);
        let payload: Vec<u8> = (0..1000u32).map(|i| (i * 7) as u8).collect();
        write(&path, &header(), &payload).unwrap();
        assert!(!temporary(&path).exists());
        let (h, p) = read(&path).unwrap();
        assert_eq!((h, p), (header(), payload.clone()));
        let good = std::fs::read(&path).unwrap();
        let damaged = |bytes: &[u8], want: &str| {
            std::fs::write(&path, bytes).unwrap();
            let e = read(&path).unwrap_err();
            assert!(e.contains(want), "{want}: {e}");
        };
        damaged(&good[..good.len() - 10], "truncated");
        damaged(&good[..30], "truncated");
        let mut flipped = good.clone();
        let n = flipped.len();
        flipped[n - 3] ^= 1;
        damaged(&flipped, "SHA-256");
        let mut newer = good.clone();
        newer[MAGIC.len()..MAGIC.len() + 4].copy_from_slice(&(FORMAT + 1).to_le_bytes());
        damaged(&newer, &format!("of format {}", FORMAT + 1));
        damaged(b"key = 1\n", "not a checkpoint");
        let mut longer = good.clone();
        longer.push(0);
        damaged(&longer, "lengths");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
