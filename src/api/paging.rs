//! The lists read a page at a time, newest first: a satellite's runs, the alerts and the
//! jobs. `limit` is the page's size, `before` the id of the last item of the page before
//! (only the items listed after it); the body stays a bare JSON array, and when more items
//! follow, `Link: <…?limit=N&before=ID&…>; rel="next"` (RFC 8288) names the next page with
//! the request's path and its other query parameters kept. The last page has no `Link`.

use axum::Json;
use axum::http::{HeaderValue, Uri, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::error::ApiError;
use crate::store::{Page, PageRequest};

/// The largest page of any list.
pub const MAX_LIMIT: u32 = 1000;
/// A page of a satellite's runs when `limit` is not given.
pub const RUNS_DEFAULT_LIMIT: u32 = 100;
/// A page of the alerts when `limit` is not given.
pub const ALERTS_DEFAULT_LIMIT: u32 = 100;
/// A page of the jobs when `limit` is not given.
pub const JOBS_DEFAULT_LIMIT: u32 = 50;

/// The paged lists, by path, with their default page size (the OpenAPI document states
/// their parameters from this table: `openapi_truth::document_paging`).
pub const PAGED_LISTS: [(&str, &str, u32); 3] = [
    ("/api/v1/satellites/{name}/runs", "runs", RUNS_DEFAULT_LIMIT),
    ("/api/v1/alerts", "alerts", ALERTS_DEFAULT_LIMIT),
    ("/api/v1/jobs", "jobs", JOBS_DEFAULT_LIMIT),
];

/// The page a list's `limit` and `before` ask for (`default_limit` when `limit` is not
/// given): a limit outside [1, [`MAX_LIMIT`]] or a `before` that is not a positive id is
/// refused naming the parameter (422, as every value out of its range; a value that is
/// not an integer is the query's 400).
pub fn page_request(
    limit: Option<i64>,
    before: Option<i64>,
    default_limit: u32,
) -> Result<PageRequest, ApiError> {
    let limit = match limit {
        None => default_limit,
        Some(n) => u32::try_from(n)
            .ok()
            .filter(|n| (1..=MAX_LIMIT).contains(n))
            .ok_or_else(|| {
                ApiError::invalid_field("limit", format!("limit {n} is outside [1, {MAX_LIMIT}]"))
            })?,
    };
    if let Some(id) = before
        && id < 1
    {
        return Err(ApiError::invalid_field(
            "before",
            format!("before {id} is not an id: a positive integer, the last id of the page before"),
        ));
    }
    Ok(PageRequest { limit, before })
}

/// A page as the API answers it: its items as a bare JSON array, and the `Link` to the
/// next page of `uri` when more items follow.
pub fn page_response<T: Serialize>(uri: &Uri, request: PageRequest, page: Page<T>) -> Response {
    let link = page
        .next_before
        .and_then(|before| HeaderValue::try_from(next_link(uri, request.limit, before)).ok());
    let mut response = Json(page.items).into_response();
    if let Some(link) = link {
        response.headers_mut().insert(header::LINK, link);
    }
    response
}

/// The `Link` header value naming the next page of `uri`: its path, `limit`, `before` and
/// the request's other query parameters, in their order.
pub fn next_link(uri: &Uri, limit: u32, before: i64) -> String {
    let mut query = form_urlencoded::Serializer::new(String::new());
    query.append_pair("limit", &limit.to_string());
    query.append_pair("before", &before.to_string());
    for (name, value) in form_urlencoded::parse(uri.query().unwrap_or_default().as_bytes()) {
        if name != "limit" && name != "before" {
            query.append_pair(&name, &value);
        }
    }
    format!("<{}?{}>; rel=\"next\"", uri.path(), query.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_next_link_keeps_the_path_and_the_other_filters() {
        let uri: Uri = "/api/v1/alerts?active=true&before=40&satellite=SCD%201&limit=2"
            .parse()
            .unwrap();
        assert_eq!(
            next_link(&uri, 2, 17),
            "</api/v1/alerts?limit=2&before=17&active=true&satellite=SCD+1>; rel=\"next\""
        );
        let bare: Uri = "/api/v1/jobs".parse().unwrap();
        assert_eq!(
            next_link(&bare, 50, 3),
            "</api/v1/jobs?limit=50&before=3>; rel=\"next\""
        );
    }

    #[test]
    fn a_page_out_of_range_is_refused_naming_its_parameter() {
        for (limit, before, field) in [
            (Some(0), None, "limit"),
            (Some(i64::from(MAX_LIMIT) + 1), None, "limit"),
            (Some(-3), None, "limit"),
            (None, Some(0), "before"),
            (None, Some(-1), "before"),
        ] {
            let e = page_request(limit, before, 10).unwrap_err();
            assert_eq!(
                e.detail.field.as_deref(),
                Some(field),
                "{limit:?} {before:?}"
            );
        }
        assert_eq!(
            page_request(None, Some(5), 10).unwrap(),
            PageRequest {
                limit: 10,
                before: Some(5)
            }
        );
        assert_eq!(
            page_request(Some(i64::from(MAX_LIMIT)), None, 10)
                .unwrap()
                .limit,
            MAX_LIMIT
        );
    }
}
