//! JSON files that carry their own checksum: the manifest, the checkpoint and the summary of a
//! campaign directory.
//!
//! A sealed file is a JSON object with one more member, `"crc32c"`: the CRC-32C of the object's
//! other members in canonical form (compact JSON, the members in the order serde_json keeps them,
//! every number as it reads back). The checksum covers the content, not the layout: a changed
//! digit, key or value breaks it, re-indenting the file does not. A file without the member is
//! an older layout's and is refused, never trusted for the absence of a field.

use std::fs;
use std::io;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::output::fs::path_error;
use crate::output::integrity::{CheckError, Damage, crc32c_append};

/// The member of a sealed file that holds its checksum.
pub const CHECKSUM_KEY: &str = "crc32c";

/// The checksum of an object's members but [`CHECKSUM_KEY`].
fn content_crc(members: &Map<String, Value>) -> u32 {
    let mut content = members.clone();
    content.remove(CHECKSUM_KEY);
    let bytes = serde_json::to_vec(&Value::Object(content)).expect("a JSON value always serialises");
    crc32c_append(0, &bytes)
}

/// A sealed object being written: `value`'s members, then `extra` ones.
pub struct Sealed {
    members: Map<String, Value>,
}

impl Sealed {
    /// The members of `value`, which serialises as a JSON object, as they read back from its text.
    pub fn of<T: Serialize>(value: &T) -> io::Result<Sealed> {
        let text = serde_json::to_string(value).map_err(io::Error::other)?;
        match serde_json::from_str(&text).map_err(io::Error::other)? {
            Value::Object(members) => Ok(Sealed { members }),
            other => Err(io::Error::other(format!("a sealed file holds an object, not {other}"))),
        }
    }

    /// Adds the member `key`.
    pub fn with(mut self, key: &str, value: impl Into<Value>) -> Sealed {
        self.members.insert(key.to_string(), value.into());
        self
    }

    /// The checksum the file will carry.
    pub fn crc32c(&self) -> u32 {
        content_crc(&self.members)
    }

    /// The file's bytes, its checksum last (indented when `pretty`, with a final newline).
    pub fn to_bytes(&self, pretty: bool) -> Vec<u8> {
        let mut members = self.members.clone();
        members.remove(CHECKSUM_KEY);
        members.insert(CHECKSUM_KEY.to_string(), content_crc(&self.members).into());
        let value = Value::Object(members);
        if pretty {
            let mut text = serde_json::to_vec_pretty(&value).expect("a JSON value always serialises");
            text.push(b'\n');
            text
        } else {
            serde_json::to_vec(&value).expect("a JSON value always serialises")
        }
    }
}

/// A sealed file as read: its members (checked against its checksum) and the checksum.
#[derive(Debug, Clone)]
pub struct Unsealed {
    /// The members but the checksum.
    pub members: Map<String, Value>,
    /// The file's checksum.
    pub crc32c: u32,
}

impl Unsealed {
    /// Reads the sealed file at `path`, `what` naming its content in a message ("a manifest"):
    /// [`Damage`] naming the file when it is not a JSON object, has no checksum or one that
    /// does not match; `Ok(None)` when there is no file.
    pub fn read(path: &Path, what: &str) -> Result<Option<Unsealed>, CheckError> {
        let text = match fs::read(path) {
            Ok(t) => t,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(path_error(path)(e).into()),
        };
        let mut members = match serde_json::from_slice(&text) {
            Ok(Value::Object(m)) => m,
            Ok(_) => return Err(Damage::new(path, format!("not {what}: not a JSON object")).into()),
            Err(e) => return Err(Damage::new(path, format!("not {what}: {e}")).into()),
        };
        let Some(recorded) = members.get(CHECKSUM_KEY) else {
            return Err(Damage::new(
                path,
                format!(
                    "has no \"{CHECKSUM_KEY}\" checksum: {what} of an older layout (or edited), which \
                     cannot be verified; fly the campaign again (--force replaces it)"
                ),
            )
            .into());
        };
        let recorded = recorded.as_u64().and_then(|c| u32::try_from(c).ok()).ok_or_else(|| {
            Damage::new(path, format!("its \"{CHECKSUM_KEY}\" is {recorded}, not a 32-bit checksum"))
        })?;
        let found = content_crc(&members);
        if found != recorded {
            return Err(Damage::new(
                path,
                format!(
                    "its content has CRC-32C {found:08x}, its \"{CHECKSUM_KEY}\" records {recorded:08x}: \
                     changed after it was written"
                ),
            )
            .into());
        }
        members.remove(CHECKSUM_KEY);
        Ok(Some(Unsealed { members, crc32c: recorded }))
    }

    /// The content as `T` ([`Damage`] naming `path` when it does not deserialise).
    pub fn parse<T: DeserializeOwned>(&self, path: &Path, what: &str) -> Result<T, Damage> {
        serde_json::from_value(Value::Object(self.members.clone()))
            .map_err(|e| Damage::new(path, format!("not {what}: {e}")))
    }

    /// The member `key` as an unsigned integer, if it is one.
    pub fn u64(&self, key: &str) -> Option<u64> {
        self.members.get(key).and_then(Value::as_u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("lander-sim-sealed-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_sealed_file_reads_back_and_any_edit_is_damage_naming_it() {
        let d = tmp("edit");
        let path = d.join("summary.json");
        let value = serde_json::json!({"runs": 300, "mean": -0.6785, "tiny": 1e-300, "big": 1e300});
        let sealed = Sealed::of(&value).unwrap().with("manifest_crc32c", 7u32);
        fs::write(&path, sealed.to_bytes(true)).unwrap();
        let back = Unsealed::read(&path, "a summary").unwrap().unwrap();
        assert_eq!((back.crc32c, back.u64("manifest_crc32c")), (sealed.crc32c(), Some(7)));
        assert_eq!(back.members["mean"], serde_json::json!(-0.6785));
        // Re-indenting is no change; a digit is.
        let text = fs::read_to_string(&path).unwrap();
        fs::write(&path, text.replace('\n', " ")).unwrap();
        assert!(Unsealed::read(&path, "a summary").is_ok());
        fs::write(&path, text.replace("-0.6785", "-0.6795")).unwrap();
        let e = Unsealed::read(&path, "a summary").unwrap_err().to_string();
        assert!(e.contains("summary.json: its content has CRC-32C") && e.contains("changed after"), "{e}");
        fs::write(&path, b"{\"runs\": 300}").unwrap();
        let e = Unsealed::read(&path, "a summary").unwrap_err().to_string();
        assert!(e.contains("summary.json: has no \"crc32c\" checksum"), "{e}");
        fs::write(&path, b"[1]").unwrap();
        let e = Unsealed::read(&path, "a summary").unwrap_err().to_string();
        assert!(e.contains("summary.json: not a summary: not a JSON object"), "{e}");
        fs::remove_file(&path).unwrap();
        assert!(Unsealed::read(&path, "a summary").unwrap().is_none());
        fs::remove_dir_all(&d).ok();
    }
}
