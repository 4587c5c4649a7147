//! Tables on transparent huge pages: [`PagedVec`], a fixed-length array of plain data that a
//! large table keeps in an anonymous mapping advised for 2 MiB pages, and a small one in a `Vec`.
//!
//! Why: a cold query of the hierarchy reads a few lines spread over its tables (a seed block, a
//! few walk nodes, a leaf record, vertex forces, a row of the dual model), and each line on a page
//! the TLB does not hold costs a page walk before the line's own miss. The second-level TLB holds
//! about 2048 entries: with 4 KiB pages that is 8 MiB of reach, less than a `normal-max`
//! hierarchy's 13 MiB of tables and 6.6 MiB of dual model, and less still after the rest of the
//! program has used the TLB between queries. With 2 MiB pages the same tables take ten entries.
//!
//! How: on Linux, a table of at least [`MIN_BYTES`] gets its own private anonymous mapping
//! ([`memmap2::MmapMut::map_anon`]) one huge page longer than it needs, so that its interior can
//! start on a 2 MiB boundary; the interior is advised `MADV_HUGEPAGE` *before* any of its pages
//! is touched (the kernel backs a madvised region with huge pages at its first fault when THP is
//! `madvise` or `always`), and only then filled. The advised length is the table rounded to whole
//! huge pages: up when the last partial page would be at least half used ([`MIN_BYTES`]), down
//! otherwise (that tail stays on 4 KiB pages), so a huge page is never more than half empty. The
//! alignment slack at the two ends is never touched, so it costs address space only.
//! [`PagedVec::memory_bytes`] counts what the table can make resident: the advised length or the
//! table's own bytes, whichever is larger.
//!
//! When huge pages are not there — another OS, a table under [`MIN_BYTES`], THP `never` or not
//! in the kernel (the advice fails: then the mapping is dropped), a failed mapping, or a kernel
//! that has no free huge page at the fault (it falls back to 4 KiB pages silently) — the table is
//! a plain `Vec` or 4 KiB-backed mapping: nothing breaks and nothing changes but speed.
//!
//! No `unsafe` here: the mapping and the advice are memmap2's safe API (`Advice::HugePage` is in
//! its safe advice set), and the mapping's bytes are viewed as `T` by bytemuck, which requires
//! `T: Pod` (no padding, every bit pattern valid) and checks alignment (the interior is 2 MiB
//! aligned; a `T` aligned beyond a 4 KiB page stays in a `Vec`).

use std::fmt;
use std::ops::{Deref, DerefMut};

use bytemuck::Pod;

/// A transparent huge page on x86-64 and most aarch64 kernels (the size the advice asks for).
pub(crate) const HUGE_PAGE: usize = 2 << 20;

/// Tables smaller than this stay in a `Vec`; a larger table's last partial huge page is advised
/// when at least this much of it is used.
pub(crate) const MIN_BYTES: usize = HUGE_PAGE / 2;

/// The smallest page, to which a mapping's length is rounded.
#[cfg_attr(not(target_os = "linux"), allow(dead_code))]
const PAGE: usize = 4096;

/// A fixed-length array of `T` that a large table keeps on huge pages (see the module docs);
/// it dereferences to `&[T]` and `&mut [T]`.
pub(crate) struct PagedVec<T: Pod> {
    store: Store<T>,
}

enum Store<T> {
    Heap(Vec<T>),
    #[cfg(target_os = "linux")]
    Mapped {
        map: memmap2::MmapMut,
        /// Where the table starts in `map` (the first 2 MiB boundary).
        offset: usize,
        /// Elements.
        len: usize,
        /// Bytes advised for huge pages from `offset`.
        advised: usize,
    },
}

impl<T: Pod> PagedVec<T> {
    /// `len` zeroed elements (all-zero bytes are a valid `T`: [`Pod`]).
    pub(crate) fn zeroed(len: usize) -> PagedVec<T> {
        match Self::mapped(len) {
            Some(store) => PagedVec { store },
            None => PagedVec {
                store: Store::Heap(vec![T::zeroed(); len]),
            },
        }
    }

    /// `len` elements, element `i` being `f(i)` (in order of `i`); the first error stops the
    /// fill and is returned.
    pub(crate) fn try_from_fn<E>(
        len: usize,
        mut f: impl FnMut(usize) -> Result<T, E>,
    ) -> Result<PagedVec<T>, E> {
        match Self::mapped(len) {
            Some(store) => {
                let mut table = PagedVec { store };
                for (i, x) in table.iter_mut().enumerate() {
                    *x = f(i)?;
                }
                Ok(table)
            }
            None => {
                let mut v = Vec::with_capacity(len);
                for i in 0..len {
                    v.push(f(i)?);
                }
                Ok(PagedVec {
                    store: Store::Heap(v),
                })
            }
        }
    }

    /// `len` elements, element `i` being `f(i)`.
    pub(crate) fn from_fn(len: usize, mut f: impl FnMut(usize) -> T) -> PagedVec<T> {
        Self::try_from_fn(len, |i| Ok::<T, std::convert::Infallible>(f(i)))
            .unwrap_or_else(|never| match never {})
    }

    /// A copy of `items`.
    pub(crate) fn from_slice(items: &[T]) -> PagedVec<T> {
        Self::from_fn(items.len(), |i| items[i])
    }

    /// Bytes the table can make resident (see the module docs): a `Vec`'s capacity, or a
    /// mapping's advised length or table length (rounded to 4 KiB), whichever is larger.
    pub(crate) fn memory_bytes(&self) -> usize {
        match &self.store {
            Store::Heap(v) => v.capacity() * size_of::<T>(),
            #[cfg(target_os = "linux")]
            Store::Mapped { len, advised, .. } => {
                (*advised).max((len * size_of::<T>()).next_multiple_of(PAGE))
            }
        }
    }

    /// Bytes of the table advised for huge pages (0 for a `Vec`).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn advised_bytes(&self) -> usize {
        match &self.store {
            Store::Heap(_) => 0,
            #[cfg(target_os = "linux")]
            Store::Mapped { advised, .. } => *advised,
        }
    }

    /// A zeroed mapping for `len` elements whose interior is advised for huge pages, or `None`
    /// (too small, another OS, a failed mapping or advice).
    #[cfg(target_os = "linux")]
    fn mapped(len: usize) -> Option<Store<T>> {
        use memmap2::{Advice, MmapMut};
        let bytes = len.checked_mul(size_of::<T>())?;
        if bytes < MIN_BYTES || align_of::<T>() > PAGE {
            return None;
        }
        let tail = bytes % HUGE_PAGE;
        let advised = if tail >= MIN_BYTES {
            bytes + (HUGE_PAGE - tail)
        } else {
            bytes - tail
        };
        let map = MmapMut::map_anon(advised.max(bytes).checked_add(HUGE_PAGE)?).ok()?;
        let at = map.as_ptr() as usize;
        let offset = at.next_multiple_of(HUGE_PAGE) - at;
        map.advise_range(Advice::HugePage, offset, advised).ok()?;
        Some(Store::Mapped {
            map,
            offset,
            len,
            advised,
        })
    }

    #[cfg(not(target_os = "linux"))]
    fn mapped(_len: usize) -> Option<Store<T>> {
        None
    }
}

impl<T: Pod> Deref for PagedVec<T> {
    type Target = [T];

    #[inline]
    fn deref(&self) -> &[T] {
        match &self.store {
            Store::Heap(v) => v,
            #[cfg(target_os = "linux")]
            Store::Mapped {
                map, offset, len, ..
            } => bytemuck::cast_slice(&map[*offset..*offset + *len * size_of::<T>()]),
        }
    }
}

impl<T: Pod> DerefMut for PagedVec<T> {
    #[inline]
    fn deref_mut(&mut self) -> &mut [T] {
        match &mut self.store {
            Store::Heap(v) => v,
            #[cfg(target_os = "linux")]
            Store::Mapped {
                map, offset, len, ..
            } => bytemuck::cast_slice_mut(&mut map[*offset..*offset + *len * size_of::<T>()]),
        }
    }
}

impl<'a, T: Pod> IntoIterator for &'a PagedVec<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;

    fn into_iter(self) -> std::slice::Iter<'a, T> {
        self.iter()
    }
}

impl<'a, T: Pod> IntoIterator for &'a mut PagedVec<T> {
    type Item = &'a mut T;
    type IntoIter = std::slice::IterMut<'a, T>;

    fn into_iter(self) -> std::slice::IterMut<'a, T> {
        self.iter_mut()
    }
}

impl<T: Pod> Default for PagedVec<T> {
    fn default() -> PagedVec<T> {
        PagedVec {
            store: Store::Heap(Vec::new()),
        }
    }
}

impl<T: Pod> From<Vec<T>> for PagedVec<T> {
    /// The `Vec` itself when it is small, else a copy on huge pages (the `Vec` is freed).
    fn from(items: Vec<T>) -> PagedVec<T> {
        match Self::mapped(items.len()) {
            Some(store) => {
                let mut table = PagedVec { store };
                table.copy_from_slice(&items);
                table
            }
            None => PagedVec {
                store: Store::Heap(items),
            },
        }
    }
}

impl<T: Pod> Clone for PagedVec<T> {
    fn clone(&self) -> PagedVec<T> {
        PagedVec::from_slice(self)
    }
}

impl<T: Pod + fmt::Debug> fmt::Debug for PagedVec<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Pod + PartialEq> PartialEq for PagedVec<T> {
    fn eq(&self, other: &PagedVec<T>) -> bool {
        **self == **other
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every constructor against the plain `Vec` of the same elements, on both sides of the
    /// size threshold and the half-page rounding; mutation through `DerefMut`, clones and
    /// equality; and the accounting against the rule of the module docs.
    #[test]
    fn tables_hold_their_elements_on_either_storage() {
        let wide = MIN_BYTES / 8; // `u64`s in MIN_BYTES
        for len in [
            0,
            1,
            wide - 1,
            wide,
            2 * wide + 5,
            3 * wide - 1,
            3 * wide + 7,
            5 * wide,
        ] {
            let expected: Vec<u64> = (0..len as u64).map(|i| i * 2654435761 % 1000003).collect();
            let a = PagedVec::from_fn(len, |i| expected[i]);
            let b = PagedVec::from(expected.clone());
            let c = PagedVec::from_slice(&expected);
            let d = a.clone();
            for t in [&a, &b, &c, &d] {
                assert_eq!(&t[..], &expected[..], "len {len}");
            }
            assert!(a == b && b == c && c == d);
            let bytes = len * 8;
            #[cfg(target_os = "linux")]
            {
                // Mapped from MIN_BYTES on (unless the advice failed: no THP in the kernel);
                // whole huge pages, rounded up when the tail is at least half a page.
                let advised = a.advised_bytes();
                if bytes < MIN_BYTES {
                    assert_eq!(advised, 0, "len {len}");
                } else if advised > 0 {
                    let pages = bytes / HUGE_PAGE + usize::from(bytes % HUGE_PAGE >= MIN_BYTES);
                    assert_eq!(advised, pages * HUGE_PAGE, "len {len}");
                    assert_eq!(a.memory_bytes(), advised.max(bytes.next_multiple_of(PAGE)));
                }
            }
            assert!(a.memory_bytes() >= bytes && a.memory_bytes() < bytes + HUGE_PAGE);
            let mut z = PagedVec::<u64>::zeroed(len);
            assert!(z.iter().all(|&x| x == 0));
            for (x, e) in z.iter_mut().zip(&expected) {
                *x = *e;
            }
            assert!(z == a);
            if len > 0 {
                z[len - 1] ^= 1;
                assert!(z != a);
            }
            let failed = PagedVec::<u64>::try_from_fn(len, |i| {
                if i + 1 == len {
                    Err(i)
                } else {
                    Ok(expected[i])
                }
            });
            assert_eq!(failed.err(), len.checked_sub(1));
        }
    }

    /// The advice took effect: the kernel backs a mapped table's advised interior with huge
    /// pages (`AnonHugePages` of its mapping in /proc/self/smaps). Checked only where THP is
    /// `madvise` or `always`: with `never` (or no THP, or not Linux) the advice is refused or
    /// ignored and the table lives on 4 KiB pages, which is correct, only slower — so the test
    /// cannot require huge pages there. Where it is checked, a kernel out of free huge pages
    /// would also fall back silently; 8 MiB of it being unavailable on a test machine would be
    /// a finding in itself.
    #[test]
    fn advised_tables_are_backed_by_huge_pages_when_thp_allows() {
        let table = PagedVec::<u64>::from_fn(4 * HUGE_PAGE / 8 + 3, |i| i as u64);
        assert_eq!(table[12345], 12345);
        let Some(mode) = thp_mode() else {
            eprintln!("no THP setting readable: huge pages not checked");
            return;
        };
        if mode != "madvise" && mode != "always" {
            eprintln!("THP is {mode}: huge pages not checked");
            return;
        }
        assert_eq!(table.advised_bytes(), 4 * HUGE_PAGE);
        let huge = anon_huge_bytes(table.as_ptr() as usize).expect("the table's mapping in smaps");
        assert!(
            huge >= HUGE_PAGE,
            "THP {mode}, but the table's mapping has {huge} bytes of huge pages"
        );
    }

    /// The bracketed mode of /sys/kernel/mm/transparent_hugepage/enabled.
    fn thp_mode() -> Option<String> {
        let s = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled").ok()?;
        let open = s.find('[')?;
        let close = s[open..].find(']')? + open;
        Some(s[open + 1..close].to_string())
    }

    /// `AnonHugePages` (bytes) of the mapping of /proc/self/smaps that holds `addr`.
    pub(crate) fn anon_huge_bytes(addr: usize) -> Option<usize> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            let first = line.split_whitespace().next().unwrap_or("");
            if let Some((lo, hi)) = first.split_once('-') {
                if let (Ok(lo), Ok(hi)) =
                    (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
                {
                    inside = lo <= addr && addr < hi;
                    continue;
                }
            }
            match line.strip_prefix("AnonHugePages:") {
                Some(rest) if inside => {
                    let kb: usize = rest.trim().trim_end_matches("kB").trim().parse().ok()?;
                    return Some(kb * 1024);
                }
                _ => {}
            }
        }
        None
    }
}
