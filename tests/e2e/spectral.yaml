# Spectral's OpenAPI rules, all of them, as `make test` lints http/openapi.json with them.
extends: ["spectral:oas"]
