//! Objects handed to the importer as opaque pointers (instances, FMU states) carry a tag, so
//! that a pointer coming back can be checked before it is used, and a freed one is refused in
//! the common case of an importer reusing it (reading freed memory is still undefined; this
//! catches the mistake, it does not make it safe).

use core::ffi::c_void;

/// An object whose first field is its tag.
///
/// # Safety
/// The implementing type is `#[repr(C)]` with a `u64` tag as its first field, so that the tag
/// can be read through a raw pointer before any reference to the object exists.
pub unsafe trait Tagged {
    /// The value of the tag while the object is alive.
    const TAG: u64;
}

/// A tag for objects of `kind` belonging to `name` (a model identifier): FNV-1a 64 of both,
/// never 0 (a cleared tag).
pub const fn tag_for(kind: &str, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let (a, b) = (kind.as_bytes(), name.as_bytes());
    let mut i = 0;
    while i < a.len() + 1 + b.len() {
        let byte = if i < a.len() { a[i] } else if i == a.len() { 0 } else { b[i - a.len() - 1] };
        h = (h ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    if h == 0 { 1 } else { h }
}

/// The tag of the object behind `ptr`, or 0 for NULL or a misaligned pointer: what the exports
/// read once to choose the model a call is for.
///
/// # Safety
/// As `from_handle`: `ptr` is NULL or points to at least 8 readable bytes.
#[inline(always)]
pub unsafe fn tag_of(ptr: *mut c_void) -> u64 {
    let p = ptr as *const u64;
    if p.is_null() || !p.is_aligned() {
        return 0;
    }
    // SAFETY: per the contract.
    unsafe { p.read() }
}

/// Box `object` and hand it out.
pub fn into_handle<T: Tagged>(object: Box<T>) -> *mut c_void {
    Box::into_raw(object) as *mut c_void
}

/// The object behind `ptr`, if `ptr` is non-NULL, aligned and carries `T`'s tag.
///
/// # Safety
/// `ptr` must be NULL or point to at least 8 readable bytes: in practice, a pointer made by
/// `into_handle::<T>` (freed pointers are refused while the allocator leaves the tag cleared,
/// which is the best an FMU can do). No other reference to the object may be alive.
#[inline]
pub unsafe fn from_handle<'a, T: Tagged>(ptr: *mut c_void) -> Option<&'a mut T> {
    let object = ptr as *mut T;
    if object.is_null() || !object.is_aligned() {
        return None;
    }
    // SAFETY: per the contract, 8 bytes are readable; T's first field is the u64 tag (Tagged),
    // and a raw read makes no claim about the rest of the object yet.
    let tag = unsafe { (object as *const u64).read() };
    if tag != T::TAG {
        return None;
    }
    // SAFETY: the tag says this is a live T made by into_handle; no other reference exists.
    Some(unsafe { &mut *object })
}

/// Clear the tag and free the object.
///
/// # Safety
/// `ptr` must have come from `into_handle::<T>`, passed `from_handle`, and no reference to the
/// object may outlive this call.
pub unsafe fn free_handle<T: Tagged>(ptr: *mut c_void) {
    let raw = ptr as *mut T;
    // SAFETY: per the contract above. The tag is cleared first, so that a later use of the
    // dangling pointer is refused as long as the allocator has not reused the memory.
    unsafe {
        (raw as *mut u64).write(0);
        drop(Box::from_raw(raw));
    }
}
