//! The `fmuResourceLocation` URI of fmi2Instantiate → a local folder.

use std::path::PathBuf;

/// Why a resource location was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResourceUriError {
    #[error("resource location '{0}' is not a file:// URI (only local file URIs are supported)")]
    NotFileUri(String),
    #[error("resource location '{0}' names a remote host (only file:/// or file://localhost/)")]
    RemoteHost(String),
    #[error("resource location '{0}' has a bad percent escape")]
    BadEscape(String),
}

/// Converts `file:///a/b`, `file://localhost/a/b` or `file:/a/b` (percent-encoded) into a path.
pub fn resource_dir(uri: &str) -> Result<PathBuf, ResourceUriError> {
    let rest = uri
        .strip_prefix("file:")
        .ok_or_else(|| ResourceUriError::NotFileUri(uri.to_owned()))?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // Authority part up to the next '/'.
        let (host, p) = match after.find('/') {
            Some(k) => (&after[..k], &after[k..]),
            None => (after, "/"),
        };
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(ResourceUriError::RemoteHost(uri.to_owned()));
        }
        p
    } else {
        rest
    };
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = bytes
                .get(k + 1..k + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| ResourceUriError::BadEscape(uri.to_owned()))?;
            out.push(hex);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    #[cfg(unix)]
    let p = {
        use std::os::unix::ffi::OsStringExt;
        PathBuf::from(std::ffi::OsString::from_vec(out))
    };
    #[cfg(not(unix))]
    let p = PathBuf::from(String::from_utf8_lossy(&out).into_owned());
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_usual_forms() {
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources/").unwrap(),
            PathBuf::from("/tmp/a b/resources/")
        );
        assert_eq!(
            resource_dir("file://localhost/x").unwrap(),
            PathBuf::from("/x")
        );
        assert_eq!(resource_dir("file:/x/y").unwrap(), PathBuf::from("/x/y"));
    }

    #[test]
    fn rejects_others() {
        assert!(matches!(
            resource_dir("http://h/x"),
            Err(ResourceUriError::NotFileUri(_))
        ));
        assert!(matches!(
            resource_dir("file://server/x"),
            Err(ResourceUriError::RemoteHost(_))
        ));
        assert!(matches!(
            resource_dir("file:///x%zz"),
            Err(ResourceUriError::BadEscape(_))
        ));
    }
}
