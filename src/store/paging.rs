//! Keyset paging of the lists read newest first (a satellite's runs, the alerts, the
//! jobs): a page is at most `limit` items past a cursor, read with one more so that the
//! store knows whether another page follows without counting the list.

/// Which page of a list, newest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PageRequest {
    /// At most this many items.
    pub limit: u32,
    /// Only the items listed after the item of this id (`None`: from the newest).
    pub before: Option<i64>,
}

impl PageRequest {
    /// The first page of at most `limit` items.
    pub fn first(limit: u32) -> PageRequest {
        PageRequest {
            limit,
            before: None,
        }
    }

    /// The cursor as the queries bind it: `id < ?` holds for every item of the first page.
    pub(super) fn before_id(&self) -> i64 {
        self.before.unwrap_or(i64::MAX)
    }

    /// The `LIMIT` the queries bind: one item more than the page, which tells whether
    /// another page follows.
    pub(super) fn fetch(&self) -> i64 {
        i64::from(self.limit) + 1
    }

    /// The page of `rows` read with [`PageRequest::fetch`] items at most, newest first;
    /// `id` is an item's cursor.
    pub(super) fn page<T>(&self, mut rows: Vec<T>, id: impl Fn(&T) -> i64) -> Page<T> {
        let limit = usize::try_from(self.limit).unwrap_or(usize::MAX);
        let next_before = if rows.len() > limit {
            rows.truncate(limit);
            rows.last().map(id)
        } else {
            None
        };
        Page {
            items: rows,
            next_before,
        }
    }
}

/// One page of a list, newest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Page<T> {
    /// The page's items.
    pub items: Vec<T>,
    /// When more items follow: the `before` of the next page (the last item's id).
    pub next_before: Option<i64>,
}

impl<T> Page<T> {
    /// The same page with each item mapped by `f`.
    pub fn map<U>(self, f: impl FnMut(T) -> U) -> Page<U> {
        Page {
            items: self.items.into_iter().map(f).collect(),
            next_before: self.next_before,
        }
    }
}
