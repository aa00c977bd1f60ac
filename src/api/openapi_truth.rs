//! What the OpenAPI document says beyond the handlers' own annotations, so that it tells
//! the truth: the array schemas with fixed lengths and per-item ranges, and the error
//! statuses that the shared layers answer for every operation (malformed input, token,
//! body limit, content type, validation, time limit, a busy store).

use utoipa::openapi::path::Operation;
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};
use utoipa::openapi::{ContentBuilder, HeaderBuilder, OpenApi, Ref, ResponseBuilder};

use super::validate::{MAX_INERTIA_KG_M2, MAX_STATIC_MARGIN_M};

/// `inertia_kg_m2`: exactly three numbers, each in (0, 1e8] kg·m².
pub fn inertia_schema() -> ArrayBuilder {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .exclusive_minimum(Some(0.0))
                .maximum(Some(MAX_INERTIA_KG_M2)),
        )
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some("I_x, I_y, I_z (kg·m²), each in (0, 1e8]"))
}

/// `static_margin_m`: exactly three numbers, each in [−100, 100] m.
pub fn static_margin_schema() -> ArrayBuilder {
    ArrayBuilder::new()
        .items(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(-MAX_STATIC_MARGIN_M))
                .maximum(Some(MAX_STATIC_MARGIN_M)),
        )
        .min_items(Some(3))
        .max_items(Some(3))
        .description(Some("me_x, me_y, me_z (m), each in [−100, 100]"))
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
fn add(op: &mut Operation, status: u16, description: &str) {
    let key = status.to_string();
    if op.responses.responses.contains_key(&key) {
        return;
    }
    let mut response = error_response(description);
    if status == 503 {
        response.headers.insert(
            "Retry-After".into(),
            utoipa::openapi::RefOr::T(
                HeaderBuilder::new()
                    .schema(Some(
                        ObjectBuilder::new()
                            .schema_type(Type::Integer)
                            .minimum(Some(1)),
                    ))
                    .description(Some("seconds to wait before retrying"))
                    .build(),
            ),
        );
    }
    op.responses
        .responses
        .insert(key, utoipa::openapi::RefOr::T(response));
}

/// Documents, on every operation, the error statuses the shared layers answer: 400
/// (malformed JSON, query or path), 401/403 (operations with a token), 404 (a named
/// resource), 408 (time limit), 413/415/422 (a body), 422 (query values), 503 (store
/// busy, with `Retry-After`).
pub fn document_shared_statuses(doc: &mut OpenApi) {
    for (path, item) in doc.paths.paths.iter_mut() {
        let has_path_params = path.contains('{');
        for op in [
            item.get.as_mut(),
            item.put.as_mut(),
            item.post.as_mut(),
            item.delete.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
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
            if has_body || has_query || has_path_params {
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
