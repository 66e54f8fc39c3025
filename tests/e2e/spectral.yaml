# Spectral's OpenAPI rules, all of them, as `make test` lints api/openapi.json with them.
extends: ["spectral:oas"]
