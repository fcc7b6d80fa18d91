//! Errors and exit codes: bad input exits 2, a runtime failure exits 1.
//!
//! Each kind carries the fields a caller can match on (the file, line and key of a bad input;
//! the path of an I/O failure; the Vulkan call that failed); the text the command line prints
//! is built from those fields, so it reads as it always has:
//! `scene.toml:12:13: material.brass.shininess: expected a number in 0..=128, found -3`.

use std::path::PathBuf;

use ash::vk;

/// litmus's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, said so that a person can act on it; a caller matches on the kind:
///
/// ```
/// use litmus::{Error, Scene};
///
/// let bad = Scene::from_toml("[material.brass]\nshininess = -3\n").unwrap_err();
/// let Error::Input { line, key, message, .. } = &bad else { panic!("{bad}") };
/// assert_eq!((*line, key.as_deref()), (Some(2), Some("material.brass.shininess")));
/// assert!(message.starts_with("expected a number in 0..=128"));
/// assert_eq!(bad.exit_code(), 2);
///
/// let missing = Scene::load("no/such/scene.toml").unwrap_err();
/// let Error::Io { path, given: true, .. } = &missing else { panic!("{missing}") };
/// assert_eq!(path, std::path::Path::new("no/such/scene.toml"));
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The user's input is wrong: where (file, line and column, when the input is a file), the
    /// key or option, and what was expected. Exit code 2.
    #[error("{}", join(&[place(file, *line, *column), key.clone()], message))]
    Input {
        /// The file (as the user named it, or `<stdin>`), when the input is one.
        file: Option<String>,
        /// The 1-based line in `file`.
        line: Option<u32>,
        /// The 1-based column in `file`.
        column: Option<u32>,
        /// The key (`material.brass.shininess`, `object[2].mesh`), when there is one.
        key: Option<String>,
        /// What is wrong and what was expected.
        message: String,
        /// The parser's own error, when one said it (TOML's); the message says it in words.
        #[source]
        source: Option<std::sync::Arc<dyn std::error::Error + Send + Sync>>,
    },
    /// A file could not be read: `path`, and what the system said. Exit code 2 when the path
    /// is one the user named (a scene, a mesh, an option's file), 1 otherwise.
    #[error("{}", join(&[at.clone(), Some(path.display().to_string())], message))]
    Io {
        /// Where the path was named, if it was named in a file (`s.toml:5:8: object[0].mesh`).
        at: Option<String>,
        /// The path, as it was named.
        path: PathBuf,
        /// Whether the user named it.
        given: bool,
        /// What failed (`cannot read the mesh file: No such file or directory (os error 2)`).
        message: String,
        /// What the system said, when it said it (the message quotes it).
        #[source]
        source: Option<std::sync::Arc<std::io::Error>>,
    },
    /// No Vulkan loader, driver or suitable device; the message says what to install or choose.
    /// Exit code 1.
    #[error("{0}")]
    NoDevice(String),
    /// The device lacks a feature or a limit the work needs. Exit code 1.
    #[error("{message}")]
    Unsupported {
        /// The feature or limit, as Vulkan names it (`maxImageDimension2D`).
        feature: String,
        /// The whole message.
        message: String,
    },
    /// Work did not finish in time. Exit code 1.
    #[error("{message}")]
    Timeout {
        /// What was waited for (`frame`, `upload`).
        what: String,
        /// How long it was given.
        after: std::time::Duration,
        /// The whole message.
        message: String,
    },
    /// Something else failed at run time; the message says what to do. Exit code 1.
    #[error("{0}")]
    Runtime(String),
    /// A Vulkan call failed; `what` names the call and the object it was for. Exit code 1.
    #[error("Vulkan: {what} failed: {result}")]
    Vulkan {
        /// The call and the object, e.g. `vkCreateImage (slot0 color target)`.
        what: String,
        /// What the call returned.
        #[source]
        result: vk::Result,
    },
}

/// `FILE:LINE:COL`, `FILE` or nothing.
fn place(file: &Option<String>, line: Option<u32>, column: Option<u32>) -> Option<String> {
    let f = file.as_ref()?;
    Some(match (line, column) {
        (Some(l), Some(c)) => format!("{f}:{l}:{c}"),
        (Some(l), None) => format!("{f}:{l}"),
        _ => f.clone(),
    })
}

/// The parts there are, then the message, each followed by ": ".
fn join(parts: &[Option<String>], message: &str) -> String {
    let mut s = String::new();
    for p in parts.iter().flatten() {
        s.push_str(p);
        s.push_str(": ");
    }
    s.push_str(message);
    s
}

/// Where in a file an input value was read (`scene.toml:12:13`): what an input error names
/// first. The line and column are 1-based; a file alone when they are not known.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Place {
    /// The file, as the user named it (or `<stdin>`).
    pub file: String,
    /// The line in it.
    pub line: Option<u32>,
    /// The column in that line.
    pub column: Option<u32>,
}

impl Place {
    /// `file`, line and column unknown.
    pub fn file(file: impl Into<String>) -> Place {
        Place {
            file: file.into(),
            line: None,
            column: None,
        }
    }

    /// `file:line:column`.
    pub fn at(file: impl Into<String>, line: u32, column: u32) -> Place {
        Place {
            file: file.into(),
            line: Some(line),
            column: Some(column),
        }
    }

    /// The place of byte `offset` of `text`, the contents of `file`: its 1-based line and
    /// column (in bytes, as TOML's spans count).
    pub fn in_text(file: impl Into<String>, text: &str, offset: usize) -> Place {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |nl| nl + 1);
        let column = offset - start + 1;
        Place::at(file, line as u32, column as u32)
    }

    /// An [`Error::Input`] here, about `key` when there is one.
    pub fn error(&self, key: Option<&str>, message: impl Into<String>) -> Error {
        Error::Input {
            file: Some(self.file.clone()),
            line: self.line,
            column: self.column,
            key: key.map(str::to_string),
            message: message.into(),
            source: None,
        }
    }
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let shown = place(&Some(self.file.clone()), self.line, self.column);
        f.write_str(&shown.unwrap_or_default())
    }
}

impl Error {
    /// An [`Error::Input`] of a message alone (an option, a file named in the message): where
    /// the input has a place in a file, [`Place::error`] keeps it as fields.
    pub fn input(msg: impl Into<String>) -> Error {
        Error::Input {
            file: None,
            line: None,
            column: None,
            key: None,
            message: msg.into(),
            source: None,
        }
    }

    /// An [`Error::Input`] about `key` alone (no file: a scene made in code, a default).
    pub(crate) fn input_key(key: &str, message: impl Into<String>) -> Error {
        Error::Input {
            file: None,
            line: None,
            column: None,
            key: Some(key.to_string()),
            message: message.into(),
            source: None,
        }
    }

    /// An [`Error::Input`] at `file:line:column`, about `key`.
    pub(crate) fn input_at(
        file: &str,
        line: u32,
        column: u32,
        key: &str,
        message: String,
    ) -> Error {
        Place::at(file, line, column).error(Some(key), message)
    }

    /// This input error with the parser's error that caused it as its `source()`.
    pub(crate) fn caused_by(self, cause: impl std::error::Error + Send + Sync + 'static) -> Error {
        self.with_source(Some(std::sync::Arc::new(cause)))
    }

    /// An input error's cause replaced (other kinds as they are).
    fn with_source(
        self,
        cause: Option<std::sync::Arc<dyn std::error::Error + Send + Sync>>,
    ) -> Error {
        match self {
            Error::Input {
                file,
                line,
                column,
                key,
                message,
                ..
            } => Error::Input {
                file,
                line,
                column,
                key,
                message,
                source: cause,
            },
            e => e,
        }
    }

    /// An [`Error::Io`] for a path the user named (exit 2).
    pub fn io_given(path: impl Into<PathBuf>, message: String) -> Error {
        Error::Io {
            at: None,
            path: path.into(),
            given: true,
            message,
            source: None,
        }
    }

    /// An [`Error::Io`] for a path the user named (exit 2) that `doing` failed on, the system's
    /// error its cause: the message is `{doing}: {error}`.
    pub(crate) fn io_failed(path: impl Into<PathBuf>, doing: &str, error: std::io::Error) -> Error {
        Error::Io {
            at: None,
            path: path.into(),
            given: true,
            message: format!("{doing}: {error}"),
            source: Some(std::sync::Arc::new(error)),
        }
    }

    /// An [`Error::Runtime`].
    pub fn runtime(msg: impl Into<String>) -> Error {
        Error::Runtime(msg.into())
    }

    /// An [`Error::NoDevice`].
    pub(crate) fn no_device(msg: impl Into<String>) -> Error {
        Error::NoDevice(msg.into())
    }

    /// The same error said about `key`, read at `place` (`s.toml:5:8: object[2].mesh: ./x.obj:
    /// cannot ...`): for an error found later than the value that led to it was read. An input
    /// error's text becomes the message under the outer place and key; its cause stays.
    pub fn within(self, place: Option<&Place>, key: &str) -> Error {
        let subject = match place {
            Some(p) => format!("{p}: {key}"),
            None => key.to_string(),
        };
        match self {
            Error::Input { ref source, .. } => {
                let (message, source) = (self.to_string(), source.clone());
                let outer = match place {
                    Some(p) => p.error(Some(key), message),
                    None => Error::input_key(key, message),
                };
                outer.with_source(source)
            }
            Error::Io {
                at,
                path,
                given,
                message,
                source,
            } => Error::Io {
                at: Some(match at {
                    Some(a) => format!("{subject}: {a}"),
                    None => subject,
                }),
                path,
                given,
                message,
                source,
            },
            Error::Runtime(m) => Error::Runtime(format!("{subject}: {m}")),
            e => e,
        }
    }

    /// Whether the user's input is at fault (exit code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. } | Error::Io { given: true, .. })
    }

    /// Process exit code: 2 for bad input, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        if self.is_input() { 2 } else { 1 }
    }
}

/// Attach the name of what was being done to a failed Vulkan call.
pub(crate) trait VkContext<T> {
    fn ctx(self, what: impl std::fmt::Display) -> Result<T>;
}

impl<T> VkContext<T> for std::result::Result<T, vk::Result> {
    fn ctx(self, what: impl std::fmt::Display) -> Result<T> {
        self.map_err(|result| match result {
            vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY => {
                Error::Runtime(format!(
                    "Vulkan: {what} failed: {result}: out of memory; try a smaller image (--size)"
                ))
            }
            vk::Result::ERROR_DEVICE_LOST => Error::Runtime(format!(
                "Vulkan: {what} failed: the device was lost (driver crash or hang)"
            )),
            _ => Error::Vulkan {
                what: what.to_string(),
                result,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_error_at_a_place_keeps_it_as_fields_and_reads_as_before() {
        let e = Place::at("scene.toml", 12, 13).error(
            Some("material.brass.shininess"),
            "expected a number in 0..=128, found -3",
        );
        assert_eq!(
            e.to_string(),
            "scene.toml:12:13: material.brass.shininess: expected a number in 0..=128, found -3"
        );
        let Error::Input {
            file,
            line,
            column,
            key,
            message,
            ..
        } = &e
        else {
            panic!("{e:?}")
        };
        assert_eq!(file.as_deref(), Some("scene.toml"));
        assert_eq!((*line, *column), (Some(12), Some(13)));
        assert_eq!(key.as_deref(), Some("material.brass.shininess"));
        assert_eq!(message, "expected a number in 0..=128, found -3");
        assert_eq!(e.exit_code(), 2);
        // A file alone, and a place without a key.
        let e = Place::file("cube.obj").error(None, "no faces");
        assert_eq!(e.to_string(), "cube.obj: no faces");
        let e = Place::at("s.toml", 1, 1).error(None, "invalid TOML");
        assert!(
            matches!(
                &e,
                Error::Input {
                    line: Some(1),
                    key: None,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn a_message_alone_is_never_parsed_for_a_place() {
        for text in [
            "--size 0x0: expected WxH with both at least 1",
            "a: b: c",
            "s.toml:3:9: image.width = 20000: over the limit",
            "",
        ] {
            let e = Error::input(text);
            assert_eq!(e.to_string(), text);
            let Error::Input {
                file,
                line,
                key,
                message,
                ..
            } = &e
            else {
                panic!("{e:?}")
            };
            assert_eq!((file, line, key), (&None, &None, &None), "{text}");
            assert_eq!(message, text);
        }
    }

    #[test]
    fn within_puts_the_outer_place_first_and_keeps_the_kind() {
        let at = Place::at("s.toml", 5, 8);
        let io = Error::io_given("./x.obj", "cannot read the mesh file: gone".into())
            .within(Some(&at), "object[2].mesh");
        assert_eq!(
            io.to_string(),
            "s.toml:5:8: object[2].mesh: ./x.obj: cannot read the mesh file: gone"
        );
        assert!(matches!(&io, Error::Io { given: true, .. }));
        assert_eq!(io.exit_code(), 2);
        let input = Place::file("./x.obj")
            .error(None, "line 3: bad face")
            .within(Some(&at), "object[2].mesh");
        assert_eq!(
            input.to_string(),
            "s.toml:5:8: object[2].mesh: ./x.obj: line 3: bad face"
        );
        assert!(
            matches!(&input, Error::Input { file: Some(f), line: Some(5), column: Some(8), key: Some(k), .. } if f == "s.toml" && k == "object[2].mesh"),
            "{input:?}"
        );
        // A scene made in code: the key alone.
        let bare = Error::input("bad").within(None, "object[0].mesh");
        assert_eq!(bare.to_string(), "object[0].mesh: bad");
    }

    #[test]
    fn runtime_kinds_exit_1() {
        for e in [
            Error::runtime("x"),
            Error::no_device("no Vulkan device found"),
            Error::Vulkan {
                what: "vkCreateImage (x)".into(),
                result: vk::Result::ERROR_INITIALIZATION_FAILED,
            },
            Error::Io {
                at: None,
                path: "out".into(),
                given: false,
                message: "cannot write".into(),
                source: None,
            },
        ] {
            assert_eq!(e.exit_code(), 1, "{e}");
        }
    }

    #[test]
    fn an_error_keeps_its_cause_and_says_it_once() {
        use std::error::Error as _;
        let system = std::fs::metadata("no/such/scene.toml").unwrap_err();
        let missing = Error::io_failed("no/such/scene.toml", "cannot read the scene file", system);
        let cause = missing.source().expect("the system's error").to_string();
        assert_eq!(cause, "No such file or directory (os error 2)");
        assert_eq!(
            missing.to_string(),
            format!("no/such/scene.toml: cannot read the scene file: {cause}")
        );
        let within = missing.within(Some(&Place::at("s.toml", 3, 8)), "object[0].mesh");
        assert_eq!(within.source().map(|c| c.to_string()), Some(cause));
        let vulkan: Result<()> =
            Err(vk::Result::ERROR_INITIALIZATION_FAILED).ctx("vkCreateImage (x)");
        let vulkan = vulkan.unwrap_err();
        assert_eq!(
            vulkan.source().map(|c| c.to_string()),
            Some(vk::Result::ERROR_INITIALIZATION_FAILED.to_string())
        );
    }
}
