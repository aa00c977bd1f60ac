//! `/api/v1/satellites/{name}/elements`: a satellite's orbital element sets — two-line
//! element sets or CCSDS OMM (KVN, XML, JSON), chosen by `Content-Type` — that the runs
//! propagate by SGP4 to the days whose records carry no elements. Reads are open; an
//! operator may upload (all or nothing).

use axum::Json;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request, State};
use axum::http::StatusCode;
use serde::Serialize;
use utoipa::ToSchema;

use super::AppState;
use super::auth::OperatorAuth;
use super::error::{ApiError, ApiResult, ErrorBody, FieldError};
use super::extract::{ApiPath, bytes_rejection};
use crate::elements::{ElementFormat, ElementSet, ElementsError};

/// `Content-Type` of a TLE upload.
pub const TLE_CONTENT_TYPE: &str = "text/plain";
/// `Content-Type` of a CCSDS OMM upload in KVN.
pub const OMM_KVN_CONTENT_TYPE: &str = "text/x-ccsds-omm-kvn";
/// `Content-Type` of a CCSDS OMM upload in XML (`text/xml` too).
pub const OMM_XML_CONTENT_TYPE: &str = "application/xml";
/// `Content-Type` of an OMM upload in JSON.
pub const OMM_JSON_CONTENT_TYPE: &str = "application/json";

/// The format a `Content-Type` selects.
fn format_of(headers: &axum::http::HeaderMap) -> Option<ElementFormat> {
    let (essence, _) = super::extract::content_type(headers)?;
    match essence.as_str() {
        TLE_CONTENT_TYPE => Some(ElementFormat::Tle),
        OMM_KVN_CONTENT_TYPE => Some(ElementFormat::OmmKvn),
        OMM_XML_CONTENT_TYPE | "text/xml" => Some(ElementFormat::OmmXml),
        OMM_JSON_CONTENT_TYPE => Some(ElementFormat::OmmJson),
        _ => None,
    }
}

/// One stored element set (SGP4 mean elements, TEME).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ElementSetDto {
    /// Epoch (UTC), `YYYY-MM-DDTHH:MM:SS.ffffff`.
    pub epoch: String,
    /// NORAD catalogue number.
    pub norad_id: u64,
    /// International designator `YYYY-NNNP{PP}` the set carries (a TLE's line 1 columns
    /// 10–17, an OMM's `OBJECT_ID`), when it carries one.
    #[schema(example = "1993-009B")]
    pub international_designator: Option<String>,
    /// Object name, when the set carries one.
    pub object_name: Option<String>,
    /// The encoding it came in.
    pub format: ElementFormat,
    /// Who uploaded it (`api:<token name>`, `cli:<file>`).
    pub source: String,
    /// Kozai mean motion (rev/day).
    pub mean_motion_rev_day: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Inclination (deg).
    pub inclination_deg: f64,
    /// Right ascension of the ascending node (deg).
    pub raan_deg: f64,
    /// Argument of perigee (deg).
    pub argp_deg: f64,
    /// Mean anomaly (deg).
    pub mean_anomaly_deg: f64,
    /// SGP4 drag term B* (1/earth radii).
    pub bstar: f64,
}

impl From<ElementSet> for ElementSetDto {
    fn from(s: ElementSet) -> Self {
        let e = &s.elements;
        ElementSetDto {
            epoch: crate::store::element_sets::epoch_text(&s.epoch),
            norad_id: s.norad_id,
            international_designator: s.international_designator(),
            object_name: s.object_name.clone(),
            format: s.format,
            source: s.source.clone(),
            mean_motion_rev_day: e.mean_motion,
            eccentricity: e.eccentricity,
            inclination_deg: e.inclination,
            raan_deg: e.right_ascension,
            argp_deg: e.argument_of_perigee,
            mean_anomaly_deg: e.mean_anomaly,
            bstar: e.drag_term,
        }
    }
}

/// What an upload did.
#[derive(Debug, Serialize, ToSchema)]
pub struct ElementSetsUploaded {
    /// The satellite.
    pub satellite: String,
    /// Sets with a new epoch.
    pub inserted: usize,
    /// Sets that replaced a stored set of the same epoch.
    pub replaced: usize,
    /// Sets that repeat an earlier set of the upload as it is, taken once
    /// (`inserted + replaced + repeated` is the number of sets sent).
    pub repeated: usize,
    /// The satellite's sets after the upload.
    pub element_set_count: usize,
}

/// The 422 of a refused upload, naming the line (TLE) or field (OMM).
fn elements_error(e: &ElementsError) -> ApiError {
    ApiError::validation(vec![FieldError {
        row: e.row(),
        field: e.field(),
        message: e.to_string(),
    }])
}

/// A satellite's element sets, by epoch.
#[utoipa::path(get, path = "/api/v1/satellites/{name}/elements", tag = "elements",
    params(("name" = String, Path, description = "Satellite name")),
    responses((status = 200, body = Vec<ElementSetDto>), (status = 400, body = ErrorBody),
        (status = 404, body = ErrorBody)))]
pub async fn list_element_sets(
    State(state): State<AppState>,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Json<Vec<ElementSetDto>>> {
    let sets = state.store.list_element_sets(&name).await?;
    Ok(Json(sets.into_iter().map(ElementSetDto::from).collect()))
}

/// Deletes one element set (operator), named by its epoch as the list gives it
/// (`YYYY-MM-DDTHH:MM:SS.ffffff`, UTC; fewer decimals are read as zeros): a set of
/// another object, or a wrong one, that no upload of the same epoch replaces.
#[utoipa::path(delete, path = "/api/v1/satellites/{name}/elements/{epoch}", tag = "elements",
    params(("name" = String, Path, description = "Satellite name"),
        ("epoch" = String, Path, description = "The set's epoch, YYYY-MM-DDTHH:MM:SS.ffffff (UTC)")),
    security(("bearer" = [])),
    responses((status = 204, description = "Deleted"), (status = 400, body = ErrorBody),
        (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn delete_element_set(
    State(state): State<AppState>,
    _op: OperatorAuth,
    ApiPath((name, epoch)): ApiPath<(String, String)>,
) -> ApiResult<StatusCode> {
    let at = crate::store::element_sets::parse_epoch_text(&epoch).ok_or_else(|| {
        ApiError::invalid_field(
            "epoch",
            format!(
                "'{}' is not an epoch YYYY-MM-DDTHH:MM:SS.ffffff (UTC)",
                super::error::shown_key(&epoch)
            ),
        )
    })?;
    state.store.delete_element_set(&name, &at).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// Uploads element sets (operator). `Content-Type` selects the format: `text/plain`
/// two-line element sets (one or many, with or without name lines), and CCSDS OMM as
/// `text/x-ccsds-omm-kvn` (KVN), `application/xml` or `text/xml` (one `<omm>` or an
/// `<ndm>` of several) or `application/json` (one object or an array of OMM keywords).
/// Checksums, epochs and every OMM keyword are checked: the first fault → 422 naming
/// the line (`row`, TLE) or the keyword (`field`, OMM), nothing written. A set with the
/// epoch of a stored one replaces it. A set of another object than the satellite's — by
/// NORAD id (`field` `norad_id`) or by international designator (`field`
/// `international_designator`) — is refused with 422 naming the set (`row`), nothing
/// written; a set carrying no designator is taken. A satellite without a NORAD id takes
/// the sets of one object, its stored sets' (the upload's first set's when it has none;
/// 422 `field` `norad_id`). An upload holds one set per epoch: a set repeated as it is
/// is taken once, two different sets of one epoch are a 422 (`field` `epoch`).
#[utoipa::path(post, path = "/api/v1/satellites/{name}/elements", tag = "elements",
    params(("name" = String, Path, description = "Satellite name")),
    request_body(content(
        (String = "text/plain", example = "ISS (ZARYA)\n1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n"),
        (String = "text/x-ccsds-omm-kvn"),
        (String = "application/xml"),
        (Object = "application/json"))),
    security(("bearer" = [])),
    responses(
        (status = 201, body = ElementSetsUploaded),
        (status = 400, body = ErrorBody), (status = 401, body = ErrorBody), (status = 403, body = ErrorBody),
        (status = 404, body = ErrorBody), (status = 413, body = ErrorBody),
        (status = 415, body = ErrorBody), (status = 422, body = ErrorBody)))]
pub async fn upload_element_sets(
    State(state): State<AppState>,
    OperatorAuth(caller): OperatorAuth,
    ApiPath(name): ApiPath<String>,
    req: Request,
) -> ApiResult<(StatusCode, Json<ElementSetsUploaded>)> {
    let format = format_of(req.headers()).ok_or_else(|| {
        ApiError::unsupported_media_type(format!(
            "expected Content-Type: {TLE_CONTENT_TYPE} (TLE), {OMM_KVN_CONTENT_TYPE}, \
             {OMM_XML_CONTENT_TYPE} or {OMM_JSON_CONTENT_TYPE} (OMM)"
        ))
    })?;
    let bytes = Bytes::from_request(req, &state)
        .await
        .map_err(|r| bytes_rejection(r, state.settings.body_limit_bytes))?;
    // Unknown satellite → 404 before looking at the body.
    state.store.get_satellite(&name).await?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| ApiError::invalid_field("body", "the body is not UTF-8 text"))?;
    let source = format!("api:{}", caller.name);
    let sets = crate::elements::parse(text, format, &source).map_err(|e| elements_error(&e))?;
    let written = state.store.put_element_sets(&name, &sets).await?;
    let element_set_count = state.store.list_element_sets(&name).await?.len();
    state.invalidate_predictions(&name);
    Ok((
        StatusCode::CREATED,
        Json(ElementSetsUploaded {
            satellite: name,
            inserted: written.inserted,
            replaced: written.replaced,
            repeated: written.repeated,
            element_set_count,
        }),
    ))
}
