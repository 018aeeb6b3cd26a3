//! Input files read with a bound on their length, so that a file that never ends
//! (`/dev/zero`, a FIFO) or one far larger than any input of its kind is refused after
//! reading at most one byte more than the bound, instead of filling the memory.

use crate::scene::validate::memory_limit;
use std::io::Read;
use std::path::Path;

/// Longest TOML input accepted (scene, sweep and study files): 1 MiB, a thousand times the
/// longest commented scene.
pub const MAX_TOML_BYTES: u64 = 1 << 20;

/// Longest table of grains accepted: a 64th of [`memory_limit`] (a grain line holds at
/// least 16 bytes and its grain costs at most 1 KiB in a run, so a longer table would be
/// refused by the memory check anyway).
pub fn max_table_bytes() -> u64 {
    memory_limit() / 64
}

/// The bytes of `path`, or an error of kind `FileTooLarge` naming the bound when it holds
/// more than `limit` bytes (`what` names the bound).
pub fn read_limited(path: &Path, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("longer than {limit} bytes, the limit of {what}"),
        ));
    }
    Ok(bytes)
}

/// A TOML input file's text (at most [`MAX_TOML_BYTES`], UTF-8).
pub fn read_toml_text(path: &Path) -> std::io::Result<String> {
    let bytes = read_limited(path, MAX_TOML_BYTES, "a TOML input")?;
    String::from_utf8(bytes).map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "not valid UTF-8 text"))
}

/// Bytes of a checkpoint header: magic (16), version (u32), payload length (u64), CRC (u32).
const CHECKPOINT_HEADER: u64 = 32;

/// A checkpoint's bytes: its header, then at most the payload length the header announces
/// and one byte more (so that a longer file is still seen as such), refused before reading
/// when that length is above [`memory_limit`]. A file that never ends is read no further.
pub fn read_checkpoint_bytes(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut f = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    (&mut f).take(CHECKPOINT_HEADER).read_to_end(&mut bytes)?;
    let payload = bytes.get(20..28).map_or(0, |s| u64::from_le_bytes(s.try_into().unwrap()));
    let announced = payload.saturating_add(CHECKPOINT_HEADER);
    let limit = memory_limit();
    if announced > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "its header announces {announced} bytes, above the memory limit of {limit} bytes (half the machine's memory, or GRANRESP_MAX_MEMORY)"
            ),
        ));
    }
    f.take(announced + 1 - bytes.len() as u64).read_to_end(&mut bytes)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_never_ends_is_refused_at_the_bound() {
        let e = read_limited(Path::new("/dev/zero"), 1000, "a test").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert!(e.to_string().contains("longer than 1000 bytes"), "{e}");
    }

    #[test]
    fn a_file_at_the_bound_is_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, [7u8; 1000]).unwrap();
        assert_eq!(read_limited(&p, 1000, "a test").unwrap(), vec![7u8; 1000]);
    }

    #[test]
    fn a_checkpoint_is_read_no_further_than_its_header_announces() {
        assert_eq!(read_checkpoint_bytes(Path::new("/dev/zero")).unwrap().len(), 33);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c");
        let mut header = vec![0u8; 32];
        header[20..28].copy_from_slice(&(1u64 << 62).to_le_bytes());
        std::fs::write(&p, &header).unwrap();
        let e = read_checkpoint_bytes(&p).unwrap_err();
        assert!(e.to_string().contains("announces 4611686018427387936 bytes, above the memory limit"), "{e}");
    }
}
