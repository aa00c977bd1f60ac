//! What the OpenAPI document says beyond the handlers' own annotations, so that it tells
//! the truth: the array schemas with fixed lengths and per-item ranges, the error
//! statuses that the shared layers answer for every operation (malformed input, token,
//! body limit, content type, validation, time limit, a busy store), and the links from a
//! long computation's 202 to its job.

use utoipa::Number;
use utoipa::openapi::link::LinkBuilder;
use utoipa::openapi::path::Operation;
use utoipa::openapi::schema::{ArrayItems, ObjectBuilder, Schema, Type};
use utoipa::openapi::{ContentBuilder, HeaderBuilder, OpenApi, Ref, RefOr, ResponseBuilder};

use super::extract::API_PREFIX;
use super::paging;
use super::validate::{MAX_F107_SFU, MAX_KP};
use crate::model::ModelKind;
use crate::predict::Mode;
use crate::simulation::{
    MAX_ATOL, MAX_EDDY_COEFFICIENT_M4_OHM, MAX_RTOL, MAX_SIMULATION_SPIN_RATE_RPM, MIN_ATOL,
    MIN_RTOL,
};

/// Everything this module adds to the document of a server whose simulations may last up
/// to `max_simulation_s` (the one way the server and `openapi()` complete it).
pub fn complete(doc: &mut OpenApi, max_simulation_s: f64) {
    document_shared_statuses(doc);
    document_request_bounds(doc, max_simulation_s);
    document_job_links(doc);
    document_models(doc);
    document_paging(doc);
    describe_every_response(doc);
}

/// Every operation of a path.
fn operations_mut(item: &mut utoipa::openapi::PathItem) -> impl Iterator<Item = &mut Operation> {
    [
        item.get.as_mut(),
        item.put.as_mut(),
        item.post.as_mut(),
        item.delete.as_mut(),
        item.patch.as_mut(),
        item.head.as_mut(),
        item.options.as_mut(),
    ]
    .into_iter()
    .flatten()
}

/// Gives every response a description (OpenAPI 3.1 §4.8.17: `description` is required):
/// a response annotated with a body only gets the operation's summary, or its status's
/// reason phrase (RFC 9110 §15) when the operation has none.
fn describe_every_response(doc: &mut OpenApi) {
    for item in doc.paths.paths.values_mut() {
        for op in operations_mut(item) {
            let summary = op.summary.clone().filter(|s| !s.trim().is_empty());
            for (status, response) in op.responses.responses.iter_mut() {
                let RefOr::T(response) = response else {
                    continue;
                };
                if response.description.trim().is_empty() {
                    let reason = status
                        .parse::<u16>()
                        .ok()
                        .and_then(|s| axum::http::StatusCode::from_u16(s).ok())
                        .and_then(|s| s.canonical_reason())
                        .unwrap_or("Response");
                    response.description = match &summary {
                        Some(summary) => format!("{reason}: {}", summary.trim_end_matches('.')),
                        None => reason.to_owned(),
                    };
                }
            }
        }
    }
}

/// The models as the document lists them: every [`ModelKind`], from its own list, so a
/// new model is listed where it is accepted.
pub fn model_list() -> String {
    ModelKind::ALL
        .iter()
        .map(|m| format!("`{}`", m.as_str()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn set_description(s: &mut RefOr<Schema>, text: &str) {
    match s {
        RefOr::T(Schema::Object(o)) => o.description = Some(text.to_owned()),
        RefOr::T(Schema::OneOf(o)) => o.description = Some(text.to_owned()),
        RefOr::Ref(r) => r.description = text.to_owned(),
        _ => {}
    }
}

/// Describes the `model` of a prediction request and of an evaluation's query with every
/// [`ModelKind`] ([`model_list`]).
pub fn document_models(doc: &mut OpenApi) {
    let list = model_list();
    let body =
        format!("Model: one of {list} (default `seed001`); `GET /api/v1/models` lists them.");
    if let Some(components) = doc.components.as_mut()
        && let Some(RefOr::T(Schema::Object(o))) = components.schemas.get_mut("PredictionRequest")
        && let Some(p) = o.properties.get_mut("model")
    {
        set_description(p, &body);
    }
    let query = format!(
        "The model under evaluation, one of {list} (default `combined`), scored beside \
         `seed001`, `persistence` and `trend` (and `combined` for `filter`); \
         `GET /api/v1/models` lists them."
    );
    for (path, item) in doc.paths.paths.iter_mut() {
        if !path.ends_with("/evaluation") {
            continue;
        }
        for op in [item.get.as_mut()].into_iter().flatten() {
            for p in op.parameters.iter_mut().flatten() {
                if let RefOr::T(p) = p
                    && p.name == "model"
                {
                    p.description = Some(query.clone());
                }
            }
        }
    }
}

/// The largest `before` a paged list takes: an id is a 64-bit signed integer.
fn largest_id() -> Number {
    Number::Int(isize::try_from(i64::MAX).unwrap_or(isize::MAX))
}

/// States the paging parameters of every list of [`paging::PAGED_LISTS`] from the
/// constants the handlers check: `limit` an integer in [1, [`paging::MAX_LIMIT`]] with its
/// default, `before` a positive 64-bit id.
pub fn document_paging(doc: &mut OpenApi) {
    for (path, what, default) in paging::PAGED_LISTS {
        let Some(op) = doc.paths.paths.get_mut(path).and_then(|i| i.get.as_mut()) else {
            continue;
        };
        for p in op.parameters.iter_mut().flatten() {
            let RefOr::T(p) = p else { continue };
            let (description, maximum) = match p.name.as_str() {
                "limit" => (
                    format!(
                        "At most this many {what} (default {default}, at most {})",
                        paging::MAX_LIMIT
                    ),
                    Number::Int(isize::try_from(paging::MAX_LIMIT).unwrap_or(isize::MAX)),
                ),
                "before" => (
                    format!(
                        "Only the {what} listed after the one of this id: the last id of \
                         the page before (a page's `Link: rel=\"next\"` names the next page)"
                    ),
                    largest_id(),
                ),
                _ => continue,
            };
            p.description = Some(description);
            if let Some(RefOr::T(schema)) = p.schema.as_mut() {
                set_integer_bounds(schema, Number::Int(1), maximum);
            }
        }
    }
}

/// Sets an integer schema's inclusive bounds (every branch of a `oneOf` that is not null).
fn set_integer_bounds(schema: &mut Schema, minimum: Number, maximum: Number) {
    match schema {
        Schema::Object(o) => {
            o.minimum = Some(minimum);
            o.maximum = Some(maximum);
        }
        Schema::OneOf(one) => {
            for item in &mut one.items {
                if let RefOr::T(s @ Schema::Object(_)) = item
                    && !matches!(s, Schema::Object(o) if o.schema_type == Type::Null.into())
                {
                    set_integer_bounds(s, minimum.clone(), maximum.clone());
                }
            }
        }
        _ => {}
    }
}

/// The job resource's operations that a 202 `WorkJob` links to, by link name: the job,
/// its result, its cancellation.
const JOB_LINKS: [(&str, &str, &str); 3] = [
    ("job", "get", "/api/v1/jobs/{id}"),
    ("result", "get", "/api/v1/jobs/{id}/result"),
    ("cancel", "delete", "/api/v1/jobs/{id}"),
];

/// Links every 202 answer of a long computation (a `WorkJob` body, `Location:
/// /api/v1/jobs/{id}`) to the job's operations with `id = $response.body#/id`, so that a
/// client or a generated one can follow a computation to its end from the document alone.
pub fn document_job_links(doc: &mut OpenApi) {
    let operation_id = |doc: &OpenApi, method: &str, path: &str| {
        let item = doc.paths.paths.get(path)?;
        let op = match method {
            "get" => item.get.as_ref(),
            "delete" => item.delete.as_ref(),
            _ => None,
        }?;
        op.operation_id.clone()
    };
    let links: Vec<(&str, String)> = JOB_LINKS
        .iter()
        .filter_map(|(name, method, path)| Some((*name, operation_id(doc, method, path)?)))
        .collect();
    let work_job = "#/components/schemas/WorkJob";
    for item in doc.paths.paths.values_mut() {
        for op in [item.put.as_mut(), item.post.as_mut(), item.get.as_mut()]
            .into_iter()
            .flatten()
        {
            let Some(RefOr::T(accepted)) = op.responses.responses.get_mut("202") else {
                continue;
            };
            let is_job = accepted
                .content
                .values()
                .any(|c| matches!(c, RefOr::T(c) if matches!(&c.schema, Some(RefOr::Ref(r)) if r.ref_location == work_job)));
            if !is_job {
                continue;
            }
            for (name, id) in &links {
                accepted.links.insert(
                    (*name).to_owned(),
                    RefOr::T(
                        LinkBuilder::new()
                            .operation_id(id.clone())
                            .parameter("id", "$response.body#/id")
                            .description(format!("The computation's {name} (`id` of the 202 body)"))
                            .build(),
                    ),
                );
            }
        }
    }
}

/// A run's prediction mode as the API reads it: `daily_update` or `no_update` (as it
/// writes them), or `daily-update`, `no-update` (the CLI's and the evaluation report's).
pub fn mode_schema() -> ObjectBuilder {
    modes_schema(&[Mode::DailyUpdate, Mode::NoUpdate])
}

/// An evaluation's mode as the API reads it: [`mode_schema`]'s and `forecast`.
pub fn evaluation_mode_schema() -> ObjectBuilder {
    modes_schema(&Mode::ALL)
}

/// The spellings of `modes` that the API reads ([`Mode::from_api`]): its own first, then
/// the CLI's where they differ.
pub fn mode_spellings(modes: &[Mode]) -> Vec<&'static str> {
    let own = modes.iter().map(|m| m.stored_name());
    let cli = modes
        .iter()
        .filter(|m| m.as_str() != m.stored_name())
        .map(|m| m.as_str());
    own.chain(cli).collect()
}

fn modes_schema(modes: &[Mode]) -> ObjectBuilder {
    let own: Vec<String> = modes
        .iter()
        .map(|m| format!("`{}`", m.stored_name()))
        .collect();
    let cli: Vec<String> = modes
        .iter()
        .filter(|m| m.as_str() != m.stored_name())
        .map(|m| format!("`{}`", m.as_str()))
        .collect();
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(mode_spellings(modes)))
        .description(Some(format!(
            "{} (as the API writes it); {} (the CLI's `--mode` and the evaluation report's spelling) are read alike",
            own.join(", "),
            cli.join(", ")
        )))
}

/// Bounds of a number: `(minimum, exclusive?)`, `(maximum, exclusive?)`.
type Bounds = (Option<(f64, bool)>, Option<(f64, bool)>);

fn set_bounds(schema: &mut Schema, (lo, hi): Bounds) {
    match schema {
        Schema::Object(o) => {
            if let Some((v, exclusive)) = lo {
                if exclusive {
                    o.exclusive_minimum = Some(Number::Float(v));
                } else {
                    o.minimum = Some(Number::Float(v));
                }
            }
            if let Some((v, exclusive)) = hi {
                if exclusive {
                    o.exclusive_maximum = Some(Number::Float(v));
                } else {
                    o.maximum = Some(Number::Float(v));
                }
            }
        }
        Schema::Array(a) => {
            if let ArrayItems::RefOrSchema(items) = &mut a.items
                && let RefOr::T(item) = items.as_mut()
            {
                set_bounds(item, (lo, hi));
            }
        }
        Schema::OneOf(one) => {
            for item in &mut one.items {
                if let RefOr::T(s) = item {
                    set_bounds(s, (lo, hi));
                }
            }
        }
        _ => {}
    }
}

/// The property `prop` of the component schema `component`, if it is inline.
fn property<'a>(doc: &'a mut OpenApi, component: &str, prop: &str) -> Option<&'a mut Schema> {
    let schemas = &mut doc.components.as_mut()?.schemas;
    let RefOr::T(Schema::Object(o)) = schemas.get_mut(component)? else {
        return None;
    };
    match o.properties.get_mut(prop)? {
        RefOr::T(s) => Some(s),
        RefOr::Ref(_) => None,
    }
}

/// States, in the document, the ranges the server checks on request values that are not
/// annotated on their types: the simulation request's (`crate::simulation`'s limits, the
/// duration up to this server's `--max-simulation-s`), the quaternion's components and a
/// prediction's `space_weather_override` (those of the stored space weather).
pub fn document_request_bounds(doc: &mut OpenApi, max_simulation_s: f64) {
    let inclusive = |v: f64| Some((v, false));
    let exclusive = |v: f64| Some((v, true));
    let max_rate_rad_s = crate::units::rad_s_from_rpm(MAX_SIMULATION_SPIN_RATE_RPM);
    let bounds: [(&str, &str, Bounds); 17] = [
        (
            "RecordDto",
            "w_rpm",
            (
                inclusive(crate::input::limits::MIN_SPIN_RATE_RPM),
                inclusive(crate::input::limits::MAX_SPIN_RATE_RPM),
            ),
        ),
        (
            "SimulationRequest",
            "duration_s",
            (exclusive(0.0), inclusive(max_simulation_s)),
        ),
        // A step past the duration gives the one last row; none is longer than the
        // longest duration.
        (
            "SimulationRequest",
            "output_step_s",
            (exclusive(0.0), inclusive(max_simulation_s)),
        ),
        // A negative P only with `allow_negative_eddy` (a rule the schema cannot state).
        (
            "SimulationRequest",
            "eddy_coefficient_m4_ohm",
            (
                inclusive(-MAX_EDDY_COEFFICIENT_M4_OHM),
                inclusive(MAX_EDDY_COEFFICIENT_M4_OHM),
            ),
        ),
        (
            "SimulationRequest",
            "rtol",
            (inclusive(MIN_RTOL), inclusive(MAX_RTOL)),
        ),
        (
            "SimulationRequest",
            "atol",
            (inclusive(MIN_ATOL), inclusive(MAX_ATOL)),
        ),
        (
            "SimulationRequest",
            "spin_rate_rpm",
            (
                inclusive(crate::input::limits::MIN_SPIN_RATE_RPM),
                inclusive(MAX_SIMULATION_SPIN_RATE_RPM),
            ),
        ),
        (
            "SimulationRequest",
            "alpha_deg",
            (inclusive(0.0), exclusive(360.0)),
        ),
        (
            "SimulationRequest",
            "delta_deg",
            (inclusive(-90.0), inclusive(90.0)),
        ),
        (
            "SimulationRequest",
            "true_anomaly_deg",
            (inclusive(-360.0), inclusive(360.0)),
        ),
        (
            "SimulationRequest",
            "body_rates_rad_s",
            (inclusive(-max_rate_rad_s), inclusive(max_rate_rad_s)),
        ),
        ("QuaternionDto", "q1", (inclusive(-1.0), inclusive(1.0))),
        ("QuaternionDto", "q2", (inclusive(-1.0), inclusive(1.0))),
        ("QuaternionDto", "q3", (inclusive(-1.0), inclusive(1.0))),
        ("QuaternionDto", "q4", (inclusive(-1.0), inclusive(1.0))),
        (
            "SpaceWeatherOverride",
            "f107_sfu",
            (exclusive(0.0), exclusive(MAX_F107_SFU)),
        ),
        (
            "SpaceWeatherOverride",
            "f107_81d_sfu",
            (exclusive(0.0), exclusive(MAX_F107_SFU)),
        ),
    ];
    for (component, prop, b) in bounds {
        if let Some(s) = property(doc, component, prop) {
            set_bounds(s, b);
        }
    }
    // The forecast horizon: one constant for the checks and the document.
    let max_horizon = f64::from(crate::predict::MAX_HORIZON_DAYS);
    if let Some(s) = property(doc, "PredictionRequest", "horizon_days") {
        set_bounds(s, (inclusive(0.0), inclusive(max_horizon)));
    }
    for item in doc.paths.paths.values_mut() {
        for op in [item.get.as_mut(), item.post.as_mut()]
            .into_iter()
            .flatten()
        {
            for p in op.parameters.iter_mut().flatten() {
                if let RefOr::T(p) = p
                    && p.name == "horizon_days"
                    && let Some(RefOr::T(s)) = p.schema.as_mut()
                {
                    set_bounds(s, (None, inclusive(max_horizon)));
                }
            }
        }
    }
    if let Some(s) = property(doc, "SpaceWeatherOverride", "kp") {
        set_bounds(s, (inclusive(0.0), inclusive(MAX_KP)));
    }
    match property(doc, "SimulationRequest", "body_rates_rad_s") {
        Some(Schema::Array(a)) => {
            a.min_items = Some(3);
            a.max_items = Some(3);
        }
        Some(Schema::OneOf(one)) => {
            for item in &mut one.items {
                if let RefOr::T(Schema::Array(a)) = item {
                    a.min_items = Some(3);
                    a.max_items = Some(3);
                }
            }
        }
        _ => {}
    }
}

fn error_response(description: &str) -> utoipa::openapi::Response {
    ResponseBuilder::new()
        .description(description)
        .content(
            "application/json",
            ContentBuilder::new()
                .schema(Some(Ref::from_schema_name("ErrorBody")))
                .build(),
        )
        .build()
}

/// Adds `status` to `op` unless the handler documented it already.
/// A 503 of any operation carries `Retry-After`, also where the handler documented the
/// status itself.
fn add(op: &mut Operation, status: u16, description: &str) {
    let key = status.to_string();
    if let Some(existing) = op.responses.responses.get_mut(&key) {
        if let (503, utoipa::openapi::RefOr::T(response)) = (status, existing) {
            response
                .headers
                .entry("Retry-After".into())
                .or_insert_with(retry_after_header);
        }
        return;
    }
    let mut response = error_response(description);
    if status == 503 {
        response
            .headers
            .insert("Retry-After".into(), retry_after_header());
    }
    op.responses
        .responses
        .insert(key, utoipa::openapi::RefOr::T(response));
}

/// The `Retry-After` header of a 503 (whole seconds).
fn retry_after_header() -> utoipa::openapi::RefOr<utoipa::openapi::header::Header> {
    utoipa::openapi::RefOr::T(
        HeaderBuilder::new()
            .schema(Some(
                ObjectBuilder::new()
                    .schema_type(Type::Integer)
                    .minimum(Some(1)),
            ))
            .description(Some("seconds to wait before retrying"))
            .build(),
    )
}

/// Documents, on every operation, the error statuses the shared layers answer: 400
/// (malformed JSON, query or path), 401/403 (operations with a token), 404 (a named
/// resource), 408 (time limit), 413/415/422 (a body), 422 (query values), 503 (store
/// busy, with `Retry-After`).
pub fn document_shared_statuses(doc: &mut OpenApi) {
    for (path, item) in doc.paths.paths.iter_mut() {
        let has_path_params = path.contains('{');
        for op in operations_mut(item) {
            let has_body = op.request_body.is_some();
            let has_query = op.parameters.as_ref().is_some_and(|ps| {
                ps.iter().any(|p| match p {
                    utoipa::openapi::RefOr::T(p) => {
                        p.parameter_in == utoipa::openapi::path::ParameterIn::Query
                    }
                    utoipa::openapi::RefOr::Ref(_) => true,
                })
            });
            let secured = op.security.as_ref().is_some_and(|s| !s.is_empty());
            if path.starts_with(API_PREFIX) {
                // Any query parameter the operation does not declare is a 400
                // (`extract::DeclaredQueries`).
                add(
                    op,
                    400,
                    "Malformed request (JSON syntax, path, or a query string that is \
                     malformed or holds a parameter the operation does not declare)",
                );
            } else if has_body || has_query || has_path_params {
                add(
                    op,
                    400,
                    "Malformed request (JSON syntax, query string or path)",
                );
            }
            if secured {
                add(op, 401, "No or unknown bearer token");
                add(op, 403, "The token's role may not do this");
            }
            if has_path_params {
                add(op, 404, "No such resource");
            }
            if has_body {
                add(op, 413, "Request body over the server's limit");
                add(op, 415, "Unsupported Content-Type");
            }
            if has_body || has_query || has_path_params {
                add(op, 422, "A value is invalid (the error names the field)");
            }
            add(
                op,
                408,
                "The request took longer than the server's time limit",
            );
            add(
                op,
                412,
                "A conditional request the server cannot honour: If-Match naming an entity \
                 tag (the server sends no ETag), or If-Match / If-None-Match on a write",
            );
            if path != "/health" {
                add(
                    op,
                    503,
                    "The store is busy with other writes; retry after Retry-After seconds",
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use serde_json::Value;

    fn doc() -> Value {
        serde_json::to_value(super::super::openapi()).unwrap()
    }

    fn resolve<'a>(doc: &'a Value, s: &'a Value) -> &'a Value {
        match s["$ref"].as_str() {
            Some(r) => &doc["components"]["schemas"][r.trim_start_matches("#/components/schemas/")],
            None => s,
        }
    }

    fn is_number(s: &Value) -> bool {
        let t = &s["type"];
        ["number", "integer"]
            .iter()
            .any(|n| t == n || t.as_array().is_some_and(|a| a.iter().any(|x| x == n)))
    }

    /// Every number a request body carries, as (component, property, schema).
    fn request_numbers(doc: &Value) -> Vec<(String, String, Value)> {
        let mut todo: Vec<String> = Vec::new();
        for item in doc["paths"].as_object().unwrap().values() {
            for op in item.as_object().unwrap().values() {
                let s = &op["requestBody"]["content"]["application/json"]["schema"];
                let s = if s["items"].is_object() {
                    &s["items"]
                } else {
                    s
                };
                if let Some(r) = s["$ref"].as_str() {
                    todo.push(r.trim_start_matches("#/components/schemas/").to_owned());
                }
            }
        }
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        while let Some(name) = todo.pop() {
            if !seen.insert(name.clone()) {
                continue;
            }
            let schema = &doc["components"]["schemas"][&name];
            for (prop, p) in schema["properties"].as_object().into_iter().flatten() {
                for branch in p["oneOf"]
                    .as_array()
                    .cloned()
                    .unwrap_or_else(|| vec![p.clone()])
                {
                    if let Some(r) = branch["$ref"].as_str() {
                        todo.push(r.trim_start_matches("#/components/schemas/").to_owned());
                    }
                    let leaf = if branch["items"].is_object() {
                        resolve(doc, &branch["items"]).clone()
                    } else {
                        branch.clone()
                    };
                    if let Some(r) = leaf["$ref"].as_str() {
                        todo.push(r.trim_start_matches("#/components/schemas/").to_owned());
                    }
                    if is_number(&leaf) {
                        out.push((name.clone(), prop.clone(), leaf));
                    }
                }
            }
        }
        out
    }

    #[test]
    fn every_number_of_a_request_body_states_its_range() {
        let doc = doc();
        let numbers = request_numbers(&doc);
        assert!(numbers.len() > 30, "{} numbers found", numbers.len());
        for (component, prop, s) in numbers {
            let lower = s.get("minimum").is_some() || s.get("exclusiveMinimum").is_some();
            let upper = s.get("maximum").is_some() || s.get("exclusiveMaximum").is_some();
            assert!(lower, "{component}.{prop}: no lower bound: {s}");
            assert!(upper, "{component}.{prop}: no upper bound: {s}");
        }
    }

    /// The document's descriptions are written for its readers: none carries a rustdoc
    /// link (`[`NAME`]`), which names a constant or a function of the code where a
    /// reader needs its value, and the values stated in words are the constants'.
    #[test]
    fn the_descriptions_carry_values_not_links_into_the_code() {
        let text = serde_json::to_string(&doc()).unwrap();
        let mut links = Vec::new();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("[`") {
            let after = &rest[i + 2..];
            if let Some(j) = after.find("`]") {
                // a Markdown link `[`x`](url)` is a link for the reader, not rustdoc's
                if !after[j + 2..].starts_with('(') {
                    links.push(after[..j].to_owned());
                }
                rest = &after[j + 2..];
            } else {
                break;
            }
        }
        assert!(
            links.is_empty(),
            "rustdoc links in the OpenAPI document: {links:?}"
        );
        assert!(text.contains("the first 100 of"));
        assert_eq!(crate::input::MAX_ERROR_DETAILS, 100);
        assert!(text.contains("more than 0.5°"));
        assert_eq!(crate::predict::RECORD_SUN_ASPECT_CONSISTENCY_DEG, 0.5);
        assert!(text.contains("at most 366"));
        assert_eq!(crate::predict::MAX_HORIZON_DAYS, 366);
        // the records' W: the document's bounds are the checks' constants
        let doc = doc();
        let w = &doc["components"]["schemas"]["RecordDto"]["properties"]["w_rpm"];
        assert_eq!(w["minimum"], crate::input::limits::MIN_SPIN_RATE_RPM, "{w}");
        assert_eq!(w["maximum"], crate::input::limits::MAX_SPIN_RATE_RPM, "{w}");
    }

    /// The forecast horizon's `maximum`, wherever the document states it, is
    /// `predict::MAX_HORIZON_DAYS`.
    #[test]
    fn the_horizon_maximum_is_the_constant() {
        let doc = doc();
        let max = f64::from(crate::predict::MAX_HORIZON_DAYS);
        let body = &doc["components"]["schemas"]["PredictionRequest"]["properties"]["horizon_days"];
        let body = body["oneOf"]
            .as_array()
            .and_then(|o| o.iter().find(|b| b["type"] != "null"))
            .unwrap_or(body);
        assert_eq!(body["maximum"].as_f64(), Some(max), "{body}");
        let mut params = 0;
        for item in doc["paths"].as_object().unwrap().values() {
            for op in item.as_object().unwrap().values() {
                for p in op["parameters"].as_array().into_iter().flatten() {
                    if p["name"] == "horizon_days" {
                        assert_eq!(p["schema"]["maximum"].as_f64(), Some(max), "{p}");
                        params += 1;
                    }
                }
            }
        }
        assert!(params >= 1, "the evaluation's horizon_days");
        // And the number is written once, in `predict`: no schema attribute repeats it.
        let literal = format!("maximum = {}", crate::predict::MAX_HORIZON_DAYS);
        for (file, text) in [
            ("dto.rs", include_str!("dto.rs")),
            ("evaluation.rs", include_str!("evaluation.rs")),
            ("runs.rs", include_str!("runs.rs")),
        ] {
            assert!(!text.contains(&literal), "{file} writes `{literal}`");
        }
    }

    /// Wherever the document describes a `model` that a request gives, it names every
    /// model.
    #[test]
    fn every_model_is_listed_where_a_model_is_given() {
        let doc = doc();
        let mut texts = vec![
            doc["components"]["schemas"]["PredictionRequest"]["properties"]["model"]["description"]
                .to_string(),
        ];
        for item in doc["paths"].as_object().unwrap().values() {
            for op in item.as_object().unwrap().values() {
                for p in op["parameters"].as_array().into_iter().flatten() {
                    if p["name"] == "model" {
                        texts.push(p["description"].to_string());
                    }
                }
            }
        }
        assert!(texts.len() >= 2, "{texts:?}");
        for text in &texts {
            for m in crate::model::ModelKind::ALL {
                assert!(text.contains(&format!("`{}`", m.as_str())), "{m:?}: {text}");
            }
        }
    }

    /// Every paged list states `limit` and `before` as integers with the bounds the
    /// handlers check, and its 200 the `Link` header of the next page.
    #[test]
    fn every_paged_list_states_its_page_bounds_and_link() {
        let doc = doc();
        for (path, what, default) in super::paging::PAGED_LISTS {
            let op = &doc["paths"][path]["get"];
            let param = |name: &str| {
                op["parameters"]
                    .as_array()
                    .and_then(|ps| ps.iter().find(|p| p["name"] == name))
                    .unwrap_or_else(|| panic!("{path}: no {name}: {op}"))
                    .clone()
            };
            let bounds = |p: &Value| {
                let s = &p["schema"];
                assert!(
                    s["type"] == "integer"
                        || s["type"]
                            .as_array()
                            .is_some_and(|t| t.contains(&"integer".into())),
                    "{path}: {p}"
                );
                (s["minimum"].as_i64(), s["maximum"].as_i64())
            };
            let limit = param("limit");
            assert_eq!(
                bounds(&limit),
                (Some(1), Some(i64::from(super::paging::MAX_LIMIT))),
                "{path}: {limit}"
            );
            let text = limit["description"].as_str().unwrap_or_default();
            assert!(
                text.contains(&format!("default {default}")) && text.contains(what),
                "{text}"
            );
            let before = param("before");
            assert_eq!(
                bounds(&before),
                (Some(1), Some(i64::MAX)),
                "{path}: {before}"
            );
            assert!(
                op["responses"]["200"]["headers"]["Link"].is_object(),
                "{path}: {}",
                op["responses"]["200"]
            );
        }
    }

    /// OpenAPI 3.1 §4.8.17: every response object has a `description`.
    #[test]
    fn every_response_has_a_description() {
        let doc = doc();
        let mut responses = 0;
        for (path, item) in doc["paths"].as_object().unwrap() {
            for (method, op) in item.as_object().unwrap() {
                for (status, response) in op["responses"].as_object().unwrap() {
                    let text = response["description"].as_str().unwrap_or("");
                    assert!(
                        !text.trim().is_empty(),
                        "{method} {path} {status}: {response}"
                    );
                    responses += 1;
                }
            }
        }
        assert!(responses > 100, "{responses} responses");
    }

    #[test]
    fn every_202_of_a_long_computation_links_to_its_job() {
        let doc = doc();
        let mut operation_ids = std::collections::HashMap::new();
        for (path, item) in doc["paths"].as_object().unwrap() {
            for (method, op) in item.as_object().unwrap() {
                if let Some(id) = op["operationId"].as_str() {
                    operation_ids.insert(id.to_owned(), (method.clone(), path.clone()));
                }
            }
        }
        let mut linked = 0;
        for (path, item) in doc["paths"].as_object().unwrap() {
            for (method, op) in item.as_object().unwrap() {
                let Some(accepted) = op["responses"].get("202") else {
                    continue;
                };
                let links = accepted["links"].as_object().unwrap_or_else(|| {
                    panic!("{method} {path}: its 202 links to its job: {accepted}")
                });
                let mut targets: Vec<(String, String)> = links
                    .values()
                    .map(|l| {
                        assert_eq!(l["parameters"]["id"], "$response.body#/id", "{l}");
                        operation_ids[l["operationId"].as_str().unwrap()].clone()
                    })
                    .collect();
                targets.sort();
                let mut expected: Vec<(String, String)> = super::JOB_LINKS
                    .iter()
                    .map(|(_, m, p)| ((*m).to_owned(), (*p).to_owned()))
                    .collect();
                expected.sort();
                assert_eq!(targets, expected, "{method} {path}");
                linked += 1;
            }
        }
        assert!(
            linked >= 4,
            "predictions, simulations, evaluation, nightly: {linked}"
        );
    }

    #[test]
    fn bodies_are_required_modes_are_enums_and_every_shared_status_is_documented() {
        let doc = doc();
        for (path, item) in doc["paths"].as_object().unwrap() {
            for (method, op) in item.as_object().unwrap() {
                let responses = &op["responses"];
                let has = |status: &str| responses.get(status).is_some();
                if let Some(body) = op.get("requestBody") {
                    // `POST /jobs/nightly` alone also runs without a body.
                    if path != "/api/v1/jobs/nightly" {
                        assert_eq!(body["required"], true, "{method} {path}: body required");
                    }
                    for s in ["400", "413", "415", "422"] {
                        assert!(has(s), "{method} {path} documents {s}");
                    }
                }
                if op
                    .get("security")
                    .is_some_and(|s| s.as_array().is_some_and(|a| !a.is_empty()))
                {
                    assert!(
                        has("401") && has("403"),
                        "{method} {path} documents 401/403"
                    );
                }
                if path.contains('{') {
                    assert!(has("404"), "{method} {path} documents 404");
                }
                if path != "/health" {
                    assert!(has("503"), "{method} {path} documents 503");
                    assert!(
                        responses["503"]["headers"].get("Retry-After").is_some(),
                        "{method} {path}: 503 has Retry-After"
                    );
                }
                for p in op["parameters"].as_array().into_iter().flatten() {
                    let is_path_param =
                        path.contains(&format!("{{{}}}", p["name"].as_str().unwrap()));
                    let expected = if is_path_param { "path" } else { "query" };
                    assert_eq!(p["in"], expected, "{method} {path} parameter {}", p["name"]);
                    if !is_path_param {
                        assert_ne!(
                            p["required"], true,
                            "{method} {path} {}: optional",
                            p["name"]
                        );
                    }
                    if p["name"] == "mode" {
                        // An evaluation also scores forecasts; a stored run is one of two.
                        // Either spelling of each is read.
                        let modes = if path.ends_with("/evaluation") {
                            serde_json::json!([
                                "daily_update",
                                "no_update",
                                "forecast",
                                "daily-update",
                                "no-update"
                            ])
                        } else {
                            serde_json::json!([
                                "daily_update",
                                "no_update",
                                "daily-update",
                                "no-update"
                            ])
                        };
                        assert_eq!(p["schema"]["enum"], modes, "{method} {path} mode");
                    }
                }
            }
        }
        let mode = &doc["components"]["schemas"]["PredictionRequest"]["properties"]["mode"];
        assert_eq!(
            mode["enum"],
            serde_json::json!(["daily_update", "no_update", "daily-update", "no-update"]),
            "{mode}"
        );
        for (schema, prop) in [
            ("SatelliteDto", "inertia_kg_m2"),
            ("SatelliteDto", "static_margin_m"),
            ("SimulationRequest", "body_rates_rad_s"),
        ] {
            let a = &doc["components"]["schemas"][schema]["properties"][prop];
            let a = a["oneOf"]
                .as_array()
                .and_then(|o| o.iter().find(|b| b["type"] != "null"))
                .unwrap_or(a);
            assert_eq!(
                (a["minItems"].as_u64(), a["maxItems"].as_u64()),
                (Some(3), Some(3)),
                "{schema}.{prop}: {a}"
            );
        }
        // Every component referenced is defined.
        let text = doc.to_string();
        for r in text.split("\"#/components/schemas/").skip(1) {
            let name = &r[..r.find('"').unwrap()];
            assert!(
                doc["components"]["schemas"].get(name).is_some(),
                "{name} is referenced but not defined"
            );
        }
    }
}
