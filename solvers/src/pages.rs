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
//! How: on Linux, a table of at least [`MIN_BYTES`] — or a [`Group`] of tables laid out one
//! after the other, which then share their huge pages — gets a private anonymous mapping
//! ([`memmap2::MmapMut::map_anon`]) one huge page longer than it needs, so that its interior can
//! start on a 2 MiB boundary; the interior is advised `MADV_HUGEPAGE` *before* any of its pages
//! is touched (the kernel backs a madvised region with huge pages at its first fault when THP is
//! `madvise` or `always`), and only then filled. The advised length is the tables' bytes rounded
//! to whole huge pages: up when the last partial page would be at least half used
//! ([`MIN_BYTES`]), down otherwise (that tail stays on 4 KiB pages), so a huge page is never more
//! than half empty. The alignment slack at the two ends is never touched: address space only.
//! [`PagedVec::memory_bytes`] counts what a table can make resident (the tables of a group add
//! up to the advised length or their bytes, whichever is larger).
//!
//! When huge pages are not there — another OS, tables under [`MIN_BYTES`], THP `never` or not
//! in the kernel (the advice fails: then the mapping is dropped), a failed mapping, or a kernel
//! that has no free huge page at the fault (it falls back to 4 KiB pages silently) — a table is a
//! plain `Vec` (a group: one heap buffer) or a 4 KiB-backed mapping: nothing breaks and nothing
//! changes but speed.
//!
//! No `unsafe` here: the mapping and the advice are memmap2's safe API (`Advice::HugePage` is in
//! its safe advice set), and the bytes are viewed as `T` by bytemuck, which requires `T: Pod` (no
//! padding, every bit pattern valid) and checks alignment (every table starts on a 64-byte
//! boundary; a `T` aligned beyond that stays in a `Vec`).

use std::fmt;
use std::ops::{Deref, DerefMut};
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

/// A transparent huge page on x86-64 and most aarch64 kernels (the size the advice asks for).
pub(crate) const HUGE_PAGE: usize = 2 << 20;

/// Tables smaller than this stay in a `Vec`; a larger table's last partial huge page is advised
/// when at least this much of it is used.
pub(crate) const MIN_BYTES: usize = HUGE_PAGE / 2;

/// The smallest page, to which a mapping's length is rounded.
const PAGE: usize = 4096;

/// Alignment of every table in a [`Buffer`] (a cache line; the tables' types need no more).
const ALIGN: usize = 64;

/// A fixed-length array of `T` that a large table keeps on huge pages (see the module docs);
/// it dereferences to `&[T]` and `&mut [T]`.
pub(crate) struct PagedVec<T: Pod> {
    store: Store<T>,
}

enum Store<T> {
    Heap(Vec<T>),
    /// `len` elements from byte `offset` of a buffer the table may share with others of its
    /// [`Group`].
    Shared {
        buffer: Arc<Buffer>,
        offset: usize,
        len: usize,
    },
}

/// One 64-byte line: the unit of a [`Buffer`] on the heap (so that it is 64-byte aligned).
#[derive(Clone, Copy, Pod, Zeroable)]
#[repr(C, align(64))]
struct Line([u8; ALIGN]);

/// The zeroed bytes of one or more tables: a mapping advised for huge pages (see the module
/// docs), or 64-byte lines on the heap when that is not possible.
enum Buffer {
    Heap {
        lines: Vec<Line>,
        /// Bytes the tables use (the first `used` of the lines' bytes).
        used: usize,
    },
    #[cfg(target_os = "linux")]
    Mapped {
        map: memmap2::MmapMut,
        /// Where the tables start in `map` (the first 2 MiB boundary).
        offset: usize,
        /// Bytes the tables use from `offset`.
        used: usize,
        /// Bytes advised for huge pages from `offset`.
        advised: usize,
    },
}

impl Buffer {
    /// `bytes` zeroed bytes, 64-byte aligned: mapped when at least [`MIN_BYTES`] on Linux and
    /// the mapping and its advice succeed, else on the heap.
    fn new(bytes: usize) -> Buffer {
        Buffer::mapped(bytes).unwrap_or_else(|| Buffer::Heap {
            lines: vec![Line::zeroed(); bytes.div_ceil(ALIGN)],
            used: bytes,
        })
    }

    #[cfg(target_os = "linux")]
    fn mapped(bytes: usize) -> Option<Buffer> {
        use memmap2::{Advice, MmapMut};
        if bytes < MIN_BYTES {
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
        Some(Buffer::Mapped {
            map,
            offset,
            used: bytes,
            advised,
        })
    }

    #[cfg(not(target_os = "linux"))]
    fn mapped(_bytes: usize) -> Option<Buffer> {
        None
    }

    #[inline]
    fn bytes(&self) -> &[u8] {
        match self {
            Buffer::Heap { lines, used } => &bytemuck::cast_slice(lines)[..*used],
            #[cfg(target_os = "linux")]
            Buffer::Mapped {
                map, offset, used, ..
            } => &map[*offset..*offset + *used],
        }
    }

    #[inline]
    fn bytes_mut(&mut self) -> &mut [u8] {
        match self {
            Buffer::Heap { lines, used } => &mut bytemuck::cast_slice_mut(lines)[..*used],
            #[cfg(target_os = "linux")]
            Buffer::Mapped {
                map, offset, used, ..
            } => &mut map[*offset..*offset + *used],
        }
    }

    /// Bytes it can make resident: the lines' capacity, or the advised length or the used
    /// length (rounded to 4 KiB), whichever is larger.
    fn memory_bytes(&self) -> usize {
        match self {
            Buffer::Heap { lines, .. } => lines.capacity() * ALIGN,
            #[cfg(target_os = "linux")]
            Buffer::Mapped { used, advised, .. } => (*advised).max(used.next_multiple_of(PAGE)),
        }
    }

    /// Bytes the tables use.
    fn used(&self) -> usize {
        match self {
            Buffer::Heap { used, .. } => *used,
            #[cfg(target_os = "linux")]
            Buffer::Mapped { used, .. } => *used,
        }
    }

    /// Bytes advised for huge pages (0 on the heap).
    fn advised(&self) -> usize {
        match self {
            Buffer::Heap { .. } => 0,
            #[cfg(target_os = "linux")]
            Buffer::Mapped { advised, .. } => *advised,
        }
    }
}

/// Several tables in one [`Buffer`], laid out one after the other (each 64-byte aligned), so
/// that they share their huge pages: at most one partly used page for all of them instead of
/// one per table. Made with the tables' sizes, filled through [`Group::table_mut`], then
/// [`Group::finish`]ed into the tables.
pub(crate) struct Group {
    buffer: Buffer,
    /// Per table: its byte offset and length.
    spans: Vec<(usize, usize)>,
}

impl Group {
    /// Tables of `bytes[k]` bytes each, zeroed.
    pub(crate) fn new(bytes: &[usize]) -> Group {
        let mut spans = Vec::with_capacity(bytes.len());
        let mut end = 0usize;
        for &b in bytes {
            spans.push((end, b));
            end = (end + b).next_multiple_of(ALIGN);
        }
        Group {
            buffer: Buffer::new(end),
            spans,
        }
    }

    /// Table `k` to fill, as elements of `T` (its length: its bytes over `size_of::<T>()`).
    ///
    /// # Panics
    ///
    /// When `k` names no table, or its bytes are no whole number of `T`s, or `T` is aligned
    /// beyond 64 bytes: a mistake of the caller, not of any input.
    pub(crate) fn table_mut<T: Pod>(&mut self, k: usize) -> &mut [T] {
        let (offset, bytes) = self.spans[k];
        bytemuck::cast_slice_mut(&mut self.buffer.bytes_mut()[offset..offset + bytes])
    }

    /// The tables, sharing the buffer; [`Group::table`] hands them out.
    pub(crate) fn finish(self) -> Finished {
        Finished {
            buffer: Arc::new(self.buffer),
            spans: self.spans,
        }
    }
}

/// A [`Group`] filled: its tables, read only.
pub(crate) struct Finished {
    buffer: Arc<Buffer>,
    spans: Vec<(usize, usize)>,
}

impl Finished {
    /// Table `k` as a [`PagedVec`] of `T` (panics as [`Group::table_mut`] does).
    pub(crate) fn table<T: Pod>(&self, k: usize) -> PagedVec<T> {
        let (offset, bytes) = self.spans[k];
        let table = PagedVec {
            store: Store::Shared {
                buffer: Arc::clone(&self.buffer),
                offset,
                len: bytes / size_of::<T>().max(1),
            },
        };
        // The same checks as the fill's, once, here: the view is then always valid.
        let _: &[T] = &table;
        table
    }
}

impl<T: Pod> PagedVec<T> {
    /// `len` zeroed elements (all-zero bytes are a valid `T`: [`Pod`]).
    pub(crate) fn zeroed(len: usize) -> PagedVec<T> {
        Self::try_from_fn(len, |_| Ok::<T, std::convert::Infallible>(T::zeroed()))
            .unwrap_or_else(|never| match never {})
    }

    /// `len` elements, element `i` being `f(i)` (in order of `i`); the first error stops the
    /// fill and is returned.
    pub(crate) fn try_from_fn<E>(
        len: usize,
        mut f: impl FnMut(usize) -> Result<T, E>,
    ) -> Result<PagedVec<T>, E> {
        let bytes = len.saturating_mul(size_of::<T>());
        if bytes < MIN_BYTES || align_of::<T>() > ALIGN {
            let mut v = Vec::with_capacity(len);
            for i in 0..len {
                v.push(f(i)?);
            }
            return Ok(PagedVec {
                store: Store::Heap(v),
            });
        }
        let mut group = Group::new(&[bytes]);
        for (i, x) in group.table_mut::<T>(0).iter_mut().enumerate() {
            *x = f(i)?;
        }
        Ok(group.finish().table(0))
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

    /// Bytes the table can make resident (see the module docs): a `Vec`'s capacity; in a
    /// buffer, its own bytes up to the next 64-byte boundary, and for the buffer's first table
    /// also the rest of the buffer (the last huge page's unused part, or the 4 KiB rounding), so
    /// that the tables of a [`Group`] add up to their buffer's [`Buffer::memory_bytes`].
    pub(crate) fn memory_bytes(&self) -> usize {
        match &self.store {
            Store::Heap(v) => v.capacity() * size_of::<T>(),
            Store::Shared {
                buffer,
                offset,
                len,
            } => {
                // Each table's span ends on a 64-byte boundary, so the spans add up to `used`.
                let own = (len * size_of::<T>()).next_multiple_of(ALIGN);
                if *offset == 0 {
                    own + (buffer.memory_bytes() - buffer.used())
                } else {
                    own
                }
            }
        }
    }

    /// Bytes of the table's buffer advised for huge pages (0 for a `Vec`, or a buffer on the
    /// heap).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn advised_bytes(&self) -> usize {
        match &self.store {
            Store::Heap(_) => 0,
            Store::Shared { buffer, .. } => buffer.advised(),
        }
    }
}

impl<T: Pod> Deref for PagedVec<T> {
    type Target = [T];

    #[inline]
    fn deref(&self) -> &[T] {
        match &self.store {
            Store::Heap(v) => v,
            Store::Shared {
                buffer,
                offset,
                len,
            } => bytemuck::cast_slice(&buffer.bytes()[*offset..*offset + *len * size_of::<T>()]),
        }
    }
}

impl<T: Pod> DerefMut for PagedVec<T> {
    /// A table whose buffer is shared with others of its [`Group`] is copied into its own first
    /// (the others keep reading what they read).
    fn deref_mut(&mut self) -> &mut [T] {
        if let Store::Shared { buffer, .. } = &mut self.store
            && Arc::get_mut(buffer).is_none()
        {
            *self = PagedVec::from_slice(self);
        }
        match &mut self.store {
            Store::Heap(v) => v,
            Store::Shared {
                buffer,
                offset,
                len,
            } => {
                let buffer = Arc::get_mut(buffer).expect("a buffer of its own (copied above)");
                bytemuck::cast_slice_mut(
                    &mut buffer.bytes_mut()[*offset..*offset + *len * size_of::<T>()],
                )
            }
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
        if items.len().saturating_mul(size_of::<T>()) < MIN_BYTES {
            return PagedVec {
                store: Store::Heap(items),
            };
        }
        PagedVec::from_slice(&items)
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
                    // The buffer holds whole 64-byte lines.
                    let used = bytes.next_multiple_of(ALIGN);
                    let pages = used / HUGE_PAGE + usize::from(used % HUGE_PAGE >= MIN_BYTES);
                    assert_eq!(advised, pages * HUGE_PAGE, "len {len}");
                    assert_eq!(a.memory_bytes(), advised.max(used.next_multiple_of(PAGE)));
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

    /// Three tables of different types in one group, against the plain `Vec`s of the same
    /// elements: each reads back what was filled, the tables' memory adds up to one buffer (one
    /// rounding for all, below the sum of separate roundings when it is mapped), and writing
    /// through one table (a copy of its own) leaves the others as they were.
    #[test]
    fn a_group_shares_one_buffer_among_its_tables() {
        let (na, nb, nc) = (MIN_BYTES / 24 + 7, 3 * MIN_BYTES / 64 + 1, 1001);
        let a: Vec<[f32; 6]> = (0..na).map(|i| [i as f32; 6]).collect();
        let b: Vec<[u32; 16]> = (0..nb).map(|i| [i as u32 ^ 0x5a5a; 16]).collect();
        let c: Vec<u8> = (0..nc).map(|i| (i % 251) as u8).collect();
        let sizes = [na * 24, nb * 64, nc];
        let mut group = Group::new(&sizes);
        group.table_mut::<[f32; 6]>(0).copy_from_slice(&a);
        group.table_mut::<[u32; 16]>(1).copy_from_slice(&b);
        group.table_mut::<u8>(2).copy_from_slice(&c);
        let done = group.finish();
        let (ta, tb, mut tc) = (
            done.table::<[f32; 6]>(0),
            done.table::<[u32; 16]>(1),
            done.table::<u8>(2),
        );
        assert!(ta[..] == a[..] && tb[..] == b[..] && tc[..] == c[..]);
        let total = ta.memory_bytes() + tb.memory_bytes() + tc.memory_bytes();
        let bytes: usize = sizes.iter().map(|b| b.next_multiple_of(ALIGN)).sum();
        assert!(
            total >= bytes && total < bytes + HUGE_PAGE,
            "{total} for {bytes}"
        );
        if ta.advised_bytes() > 0 {
            assert_eq!(ta.advised_bytes() % HUGE_PAGE, 0);
            assert_eq!(total, ta.advised_bytes().max(bytes.next_multiple_of(PAGE)));
        }
        tc[0] ^= 0xff;
        assert_eq!(tc[0], c[0] ^ 0xff);
        assert!(ta[..] == a[..] && tb[..] == b[..] && tc[1..] == c[1..]);
        assert_eq!(done.table::<u8>(2)[..], c[..]);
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
