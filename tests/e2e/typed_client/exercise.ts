// An integrator's program against the client generated from imucald's served spec
// (openapi-typescript, file `api.d.ts` beside this one once generated) with
// openapi-fetch. It must type-check with `tsc --strict` without a cast: that is the
// test of the spec as a typed client sees it. typed_client.test.mjs generates the
// types, compiles this and runs it against a real imucald.
import createClient from "openapi-fetch";
import type { paths } from "./api";

export interface Recording {
  name: string;
  text: string;
}

export interface Seen {
  run_id: string;
  summaries_run_id: string;
  devices: string[];
  etag: string;
  not_modified: number;
  history: number;
  drift_runs: number;
  px4_first_line: string;
  pointer: string;
  problem_type: string;
  spec_version: string;
}

// The value, or an error saying what is missing (narrows without an assertion).
function must<T>(value: T | undefined, what: string): T {
  if (value === undefined) throw new Error(what);
  return value;
}

function expect(ok: boolean, what: string): void {
  if (!ok) throw new Error(what);
}

// Uploads six recordings and their pose summaries, then reads what a fleet tool
// reads. Media `${string}/${string}json` keeps the JSON answers (application/json
// and application/problem+json) as the typed data and error.
export async function exercise(base: string, writeKey: string, readKey: string,
                               recordings: Recording[]): Promise<Seen> {
  const writer = createClient<paths, `${string}/${string}json`>({
    baseUrl: base, headers: { Authorization: `Bearer ${writeKey}` } });
  const reader = createClient<paths, `${string}/${string}json`>({
    baseUrl: base, headers: { Authorization: `Bearer ${readKey}` } });
  const serial = "SIM00001";

  // A multipart upload: text fields as text, the recordings as files.
  const files: Blob[] = recordings.map((r) => new File([r.text], r.name, { type: "text/plain" }));
  type UploadBody = paths["/v1/devices/{serial}/runs"]["post"]["requestBody"]["content"];
  const toForm = (body: UploadBody["multipart/form-data"] | UploadBody["application/json"]) => {
    const form = new FormData();
    if (!("recording" in body)) throw new Error("a multipart upload without recordings");
    for (const file of body.recording) form.append("recording", file, file instanceof File ? file.name : "recording");
    if (body.latitude_deg !== undefined) form.append("latitude_deg", body.latitude_deg);
    if (body.recorded_at !== undefined) form.append("recorded_at", body.recorded_at);
    if (body.operator !== undefined) form.append("operator", body.operator);
    return form;
  };
  const upload = await writer.POST("/v1/devices/{serial}/runs", {
    params: { path: { serial } },
    body: { recording: files, latitude_deg: "48.1", recorded_at: "2024-01-01T00:00:00Z", operator: "typed client" },
    bodySerializer: toForm,
  });
  const run = must(upload.data, `upload answered ${upload.response.status}: ${JSON.stringify(upload.error)}`);
  expect(upload.response.status === 201, `upload answered ${upload.response.status}`);
  if (run.kind !== "six_position") throw new Error(`a six-position upload made a ${run.kind} run`);

  // A JSON upload of the same poses' summaries: numbers as numbers.
  const summaries = await writer.POST("/v1/devices/{serial}/runs", {
    params: { path: { serial } },
    body: {
      recorded_at: "2024-01-02T00:00:00Z",
      positions: run.positions.map((p) => ({
        file: p.file, accel_mean: p.accel_mean, gyro_mean: p.gyro_mean, samples: p.samples,
        ...(p.accel_std === null ? {} : { accel_std: p.accel_std }),
        ...(p.gyro_std === null ? {} : { gyro_std: p.gyro_std }) })),
    },
  });
  const summariesRun = must(summaries.data, `summaries answered ${summaries.response.status}`);

  const devices = must((await reader.GET("/v1/devices", { params: { query: { limit: 10 } } })).data,
                       "no device list");

  // The lookup, then again with its ETag: 304.
  const lookup = await reader.GET("/v1/devices/{serial}/calibration", { params: { path: { serial } } });
  const etag = lookup.response.headers.get("ETag") ?? "";
  expect(lookup.data !== undefined && etag !== "", "no lookup or no ETag");
  const again = await reader.GET("/v1/devices/{serial}/calibration", {
    params: { path: { serial }, header: { "If-None-Match": etag } } });
  expect(again.response.status === 304, `If-None-Match answered ${again.response.status}`);

  const history = must((await reader.GET("/v1/devices/{serial}/runs", { params: { path: { serial } } })).data,
                       "no history");
  const drift = must((await reader.GET("/v1/devices/{serial}/drift", { params: { path: { serial } } })).data,
                     "no drift");

  // An export, read as text.
  const px4 = await reader.GET("/v1/devices/{serial}/calibration", {
    params: { path: { serial }, query: { format: "px4" } }, parseAs: "text" });
  const px4Text: string = must(px4.data, `px4 answered ${px4.response.status}`);

  // A field out of bounds: the problem points at it.
  const refused = await writer.POST("/v1/devices/{serial}/runs", {
    params: { path: { serial } },
    body: { recording: files, latitude_deg: "95" },
    bodySerializer: toForm,
  });
  const problem = must(refused.error, `an out-of-bounds latitude answered ${refused.response.status}`);

  const spec = must((await reader.GET("/openapi.json")).data, "no spec");

  return {
    run_id: run.run_id,
    summaries_run_id: summariesRun.run_id,
    devices: devices.devices.map((d) => d.serial),
    etag,
    not_modified: again.response.status,
    history: history.runs.length,
    drift_runs: drift.runs.length,
    px4_first_line: px4Text.split("\n")[0] ?? "",
    pointer: problem.errors?.[0]?.pointer ?? "",
    problem_type: problem.type,
    spec_version: spec.openapi,
  };
}
