//! Errors and exit codes: bad input exits 2, a runtime failure exits 1.

use ash::vk;

/// litmus's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, said so that a person can act on it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The user's input is wrong: the message names the file, line or key and what was expected.
    #[error("{0}")]
    Input(String),
    /// Something failed at run time; the message says what to do.
    #[error("{0}")]
    Runtime(String),
    /// A Vulkan call failed; `what` names the call and the object it was for.
    #[error("Vulkan: {what} failed: {result}")]
    Vulkan {
        /// The call and the object, e.g. `vkCreateImage (slot0 color target)`.
        what: String,
        /// What the call returned.
        result: vk::Result,
    },
}

impl Error {
    /// An [`Error::Input`].
    pub fn input(msg: impl Into<String>) -> Error {
        Error::Input(msg.into())
    }

    /// An [`Error::Runtime`].
    pub fn runtime(msg: impl Into<String>) -> Error {
        Error::Runtime(msg.into())
    }

    /// The same error said about `subject` (`s.toml:5:8: object[2].mesh: ./x.obj: cannot ...`):
    /// the place an input error came from, prefixed where the error is found later than read.
    pub fn within(self, subject: &str) -> Error {
        match self {
            Error::Input(m) => Error::Input(format!("{subject}: {m}")),
            Error::Runtime(m) => Error::Runtime(format!("{subject}: {m}")),
            e => e,
        }
    }

    /// Process exit code: 2 for bad input, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) => 2,
            Error::Runtime(_) | Error::Vulkan { .. } => 1,
        }
    }
}

/// Attach the name of what was being done to a failed Vulkan call.
pub trait VkContext<T> {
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
