//! Objects handed to the importer as opaque pointers (instances, FMU states) carry a tag, so
//! that a pointer coming back can be checked before it is used, and a freed one is refused in
//! the common case of an importer reusing it (reading freed memory is still undefined; this
//! catches the mistake, it does not make it safe).

use core::ffi::c_void;

/// An object with a tag field at a fixed place (`#[repr(C)]`, first field).
pub trait Tagged {
    /// The value of the tag while the object is alive.
    const TAG: u64;
    fn tag_mut(&mut self) -> &mut u64;
}

/// Box `object` and hand it out.
pub fn into_handle<T: Tagged>(object: Box<T>) -> *mut c_void {
    Box::into_raw(object) as *mut c_void
}

/// # Safety
/// `ptr` must be NULL or a pointer made by `into_handle::<T>` that has not been freed.
pub unsafe fn from_handle<'a, T: Tagged>(ptr: *mut c_void) -> Option<&'a mut T> {
    let object = ptr as *mut T;
    if object.is_null() || !object.is_aligned() {
        return None;
    }
    // SAFETY: per the contract above.
    let object = unsafe { &mut *object };
    (*object.tag_mut() == T::TAG).then_some(object)
}

/// Clear the tag and free the object.
///
/// # Safety
/// `ptr` must have come from `into_handle::<T>` and passed `from_handle`.
pub unsafe fn free_handle<T: Tagged>(ptr: *mut c_void) {
    // SAFETY: per the contract above.
    let mut object = unsafe { Box::from_raw(ptr as *mut T) };
    *object.tag_mut() = 0;
}
