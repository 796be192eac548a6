/* TEST-ONLY stand-in for bcryptprimitives.dll, which wine 8.0 lacks (real Windows 10+ has it).
 * Rust's std imports ProcessPrng from it for its random seeds (HashMap keys); this forwards to
 * advapi32's RtlGenRandom (SystemFunction036). It is placed in the test wine prefix's system32
 * only and is never shipped in an FMU. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom, advapi32 */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T size) {
    while (size > 0) {
        ULONG chunk = size > 0x40000000 ? 0x40000000 : (ULONG)size;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        size -= chunk;
    }
    return TRUE; /* the documented contract: ProcessPrng always returns TRUE */
}

BOOL WINAPI DllMain(HINSTANCE h, DWORD reason, LPVOID reserved) {
    (void)h; (void)reason; (void)reserved;
    return TRUE;
}
