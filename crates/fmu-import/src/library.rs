//! The platform's loader, the only platform-specific part of the importer: a shared library
//! opened by path and its symbols looked up by name, as any FMI importer does it (dlopen and
//! dlsym on Unix, LoadLibraryA and GetProcAddress on Windows, where tests/platforms/rust-tests.sh
//! runs the tests under wine on the DLL).

use std::ffi::{CString, c_void};
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

/// A failure of the importer, as the message a user needs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error(pub String);

impl Error {
    pub fn new(message: impl Into<String>) -> Error {
        Error(message.into())
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

/// An open shared library; closed when dropped. Function pointers taken from it are valid only
/// while it is open: keep it next to its tables, or [`Library::leak`] it.
#[derive(Debug)]
pub struct Library {
    handle: NonNull<c_void>,
    path: PathBuf,
}

// SAFETY: the handle is only passed to the loader's lookup and close functions, which are
// thread-safe on both platforms.
unsafe impl Send for Library {}
unsafe impl Sync for Library {}

impl Library {
    /// Load the library at `path` with every symbol resolved now (RTLD_NOW, RTLD_LOCAL).
    /// Opening a path again returns the same loaded library, with its count raised.
    pub fn open(path: impl AsRef<Path>) -> Result<Library, Error> {
        let path = path.as_ref().to_path_buf();
        let c = platform::c_path(&path).ok_or_else(|| Error::new(format!("{}: the path cannot be passed to the loader", path.display())))?;
        // SAFETY: a NUL-terminated path; the library's initialisers are the library's business.
        match NonNull::new(unsafe { platform::open(&c) }) {
            Some(handle) => Ok(Library { handle, path }),
            None => Err(Error::new(format!("{} {}: {}", platform::OPEN, path.display(), platform::last_error()))),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The address of `name`, or None if the library does not export it.
    pub fn symbol(&self, name: &str) -> Option<NonNull<c_void>> {
        let c = CString::new(name).ok()?;
        // SAFETY: a live handle and a NUL-terminated name.
        NonNull::new(unsafe { platform::symbol(self.handle.as_ptr(), &c) })
    }

    /// The function `name` as `F`; an error naming it if it is not exported.
    ///
    /// # Safety
    /// `F` must be the function's true C type (an `unsafe extern "C" fn`), and the pointer must
    /// not be called after the library is closed.
    pub unsafe fn function<F: Copy>(&self, name: &str) -> Result<F, Error> {
        const { assert!(size_of::<F>() == size_of::<*mut c_void>(), "a function pointer has the size of a data pointer") };
        let p = self.symbol(name).ok_or_else(|| Error::new(format!("{} does not export {name}", self.path.display())))?;
        // SAFETY: same size (checked above); the caller vouches for the type.
        Ok(unsafe { std::mem::transmute_copy::<*mut c_void, F>(&p.as_ptr()) })
    }

    /// Keep the library loaded until the process ends, so that tables taken from it may be
    /// used anywhere (the tests and the bench).
    pub fn leak(self) -> &'static Library {
        Box::leak(Box::new(self))
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        // SAFETY: a handle from open, closed once.
        unsafe { platform::close(self.handle.as_ptr()) };
    }
}

#[cfg(unix)]
mod platform {
    use std::ffi::{CStr, CString, c_void};
    use std::path::Path;

    pub const OPEN: &str = "dlopen";

    pub fn c_path(path: &Path) -> Option<CString> {
        CString::new(path.as_os_str().as_encoded_bytes()).ok()
    }
    pub unsafe fn open(path: &CStr) -> *mut c_void {
        unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) }
    }
    pub unsafe fn symbol(handle: *mut c_void, name: &CStr) -> *mut c_void {
        unsafe { libc::dlsym(handle, name.as_ptr()) }
    }
    pub unsafe fn close(handle: *mut c_void) {
        unsafe { libc::dlclose(handle) };
    }
    pub fn last_error() -> String {
        // SAFETY: dlerror returns NULL or a NUL-terminated message owned by the C library.
        let e = unsafe { libc::dlerror() };
        if e.is_null() { "unknown error".into() } else { unsafe { CStr::from_ptr(e) }.to_string_lossy().into_owned() }
    }
}

#[cfg(windows)]
mod platform {
    use std::ffi::{CStr, CString, c_char, c_void};
    use std::path::Path;

    #[link(name = "kernel32")]
    unsafe extern "system" {
        fn LoadLibraryA(name: *const c_char) -> *mut c_void;
        fn GetProcAddress(module: *mut c_void, name: *const c_char) -> *mut c_void;
        fn FreeLibrary(module: *mut c_void) -> i32;
        fn GetLastError() -> u32;
    }

    pub const OPEN: &str = "LoadLibraryA";

    /// LoadLibraryA takes the ANSI code page: only a UTF-8 (in practice ASCII) path is passed.
    pub fn c_path(path: &Path) -> Option<CString> {
        CString::new(path.to_str()?).ok()
    }
    pub unsafe fn open(path: &CStr) -> *mut c_void {
        unsafe { LoadLibraryA(path.as_ptr()) }
    }
    pub unsafe fn symbol(handle: *mut c_void, name: &CStr) -> *mut c_void {
        unsafe { GetProcAddress(handle, name.as_ptr()) }
    }
    pub unsafe fn close(handle: *mut c_void) {
        unsafe { FreeLibrary(handle) };
    }
    pub fn last_error() -> String {
        // SAFETY: no arguments; reads the calling thread's last error.
        format!("error {}", unsafe { GetLastError() })
    }
}
