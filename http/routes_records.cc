// Lab records: the profiles devices are held to (versions, never edited), and the
// certificate of a released run.
#include "domain/certificate.h"
#include "domain/json_text.h"
#include "domain/profiles.h"
#include "domain/run_kind.h"
#include "http/edge_status.h"
#include "http/routes.h"

namespace imucal::routes {
namespace {

using nlohmann::json;

Result<std::string> Model(const Call& call) { return PathName(call, "model", "product code"); }

// The product code of the device's current six-position run's recordings, or "".
Result<std::string> CurrentProductCode(ApiContext& c, const std::string& serial) {
  Result<std::optional<StoredRun>> run = c.store.CurrentRun(serial, std::string(SixPositionKind().name()));
  if (!run.ok()) return run.status();
  if (!*run) return std::string();
  return ProductCodeOf(ParseWithoutDetail((*run)->calibration_json));
}

Result<json> History(ApiContext& c, const std::string& subject) {
  Result<std::vector<ProfileVersion>> versions = c.store.ProfileVersions(subject);
  if (!versions.ok()) return versions.status();
  return ProfileHistoryJson(subject, *versions);
}

Reply Add(ApiContext& c, const Call& call, const std::string& subject, bool device,
          const std::string& location) {
  if (!ContentTypeIs(call, "application/json")) {
    return Problem(Status::Of(edge::kUnsupportedMedia,
                              "send the profile as application/json"));
  }
  Result<json> document = ReadProfileDocument(call.body, device);
  if (!document.ok()) return Problem(document.status());
  Result<std::int64_t> version = c.store.AddProfileVersion(subject, Dump(*document), call.actor);
  if (!version.ok()) return Problem(version.status());
  Result<json> history = History(c, subject);
  if (!history.ok()) return Problem(history.status());
  return Reply::Created(*history, location);
}

bool WantsHtml(const Call& call) {
  return call.Header("Accept").value_or("").find("text/html") != std::string_view::npos;
}

}  // namespace

Reply GetModelProfile(ApiContext& c, const Call& call) {
  Result<std::string> model = Model(call);
  if (!model.ok()) return Problem(model.status());
  Result<json> history = History(c, ModelSubject(*model));
  if (!history.ok()) return Problem(history.status());
  return Reply::Json(*history);
}

Reply AddModelProfile(ApiContext& c, const Call& call) {
  Result<std::string> model = Model(call);
  if (!model.ok()) return Problem(model.status());
  return Add(c, call, ModelSubject(*model), false, "/v1/models/" + *model + "/profile");
}

Reply GetDeviceProfile(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  Result<json> history = History(c, DeviceSubject(*serial));
  if (!history.ok()) return Problem(history.status());
  Result<std::string> product_code = CurrentProductCode(c, *serial);
  if (!product_code.ok()) return Problem(product_code.status());
  Result<std::optional<EffectiveProfile>> effective = DeviceProfile(c.store, *serial, *product_code);
  if (!effective.ok()) return Problem(effective.status());
  (*history)["effective"] =
      *effective ? json{{"profile", (*effective)->document}, {"sources", (*effective)->sources}}
                 : json(nullptr);
  return Reply::Json(*history);
}

Reply AddDeviceProfile(ApiContext& c, const Call& call) {
  Result<std::string> serial = Serial(call);
  if (!serial.ok()) return Problem(serial.status());
  return Add(c, call, DeviceSubject(*serial), true, "/v1/devices/" + *serial + "/profile");
}

Reply Certificate(ApiContext& c, const Call& call) {
  Result<StoredRun> run = NamedRun(c, call);
  if (!run.ok()) return Problem(run.status());
  const CertificateForm form = WantsHtml(call) ? CertificateForm::kHtml : CertificateForm::kPdf;
  // An issued certificate is rendered once, at its first request, and kept: the same
  // bytes every time. A withdrawn one (its run rejected after the release) is made
  // on each request and answers 410 Gone, with the document that says so.
  std::optional<std::string> document;
  if (run->accepted && run->certificate) {
    Result<std::optional<std::string>> kept = c.store.KeptCertificate(run->run_id, form);
    if (!kept.ok()) return Problem(kept.status());
    document = std::move(*kept);
  }
  if (!document) {
    std::string released_by = "-";
    if (run->certificate) {
      Result<std::optional<ApiKey>> key = c.store.FindKey(run->certificate->released_by);
      if (!key.ok()) return Problem(key.status());
      released_by = (*key ? (*key)->name + " " : std::string()) + "(key " +
                    run->certificate->released_by + ")";
    }
    Result<CertificateContent> content = BuildCertificate(*run, released_by);
    if (!content.ok()) return Problem(content.status());
    Result<std::string> made = form == CertificateForm::kHtml ? CertificateHtml(*content)
                                                                : CertificatePdf(*content);
    if (!made.ok()) return Problem(made.status());
    if (run->accepted) {
      made = c.store.KeepCertificate(run->run_id, form, *made);
      if (!made.ok()) return Problem(made.status());
    }
    document = std::move(*made);
  }
  const int status = run->accepted ? 200 : 410;
  if (form == CertificateForm::kHtml) {
    // It is text from uploads: no script, nothing loaded, no framing but by the
    // dashboard (same origin), whatever it says.
    return std::move(Reply{status, "text/html; charset=utf-8", std::move(*document), {}}
                         .AddVary("Accept")
                         .Header("Content-Security-Policy",
                                 "default-src 'none'; style-src 'unsafe-inline'; "
                                 "frame-ancestors 'self'; base-uri 'none'; form-action 'none'"));
  }
  return std::move(Reply{status, "application/pdf", std::move(*document), {}}
                       .AddVary("Accept")
                       .Header("Content-Disposition",
                               "inline; filename=\"" +
                                   (run->certificate ? CertificateNumber(run->certificate->number)
                                                     : std::string("certificate")) +
                                   ".pdf\""));
}

}  // namespace imucal::routes
