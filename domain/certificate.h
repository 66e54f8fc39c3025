// The calibration certificate of a released six-position or rate-table run (ISO/IEC 17025 7.8.2
// and 7.8.4): one content model, rendered as the archival PDF (cairo's PDF surface,
// fonts embedded) and as printable HTML, so that both say the same.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/status.h"
#include "domain/store.h"

namespace imucal {

struct CertificateSection {
  std::string heading;
  std::vector<std::pair<std::string, std::string>> fields;  // label, value
  std::vector<std::string> columns;                         // a table's header, if any
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> paragraphs;
};

struct CertificateContent {
  std::string number;  // "IMUCAL-000042"
  std::string title;
  std::vector<CertificateSection> sections;
};

// "IMUCAL-" and the store's number, six digits at least.
std::string CertificateNumber(std::int64_t number);

// How every value is printed, what the tests compare the PDF's text with. With its
// expanded uncertainty U (JCGM 100 §7.2.6): U to two significant digits, the value
// to the same decimal place ("-0.0390" with "0.0057"). Without one: six
// significant digits ("%.6g").
std::string CertificateValue(double value, std::optional<double> expanded_uncertainty = std::nullopt);

// A run rejected after its release gets its certificate marked withdrawn, with the
// reason first. kConflict for a run that was never released (it has no number); kInvalidInput
// for one that is not a six-position or rate-table run with an uncertainty budget
// (seed mode, summaries without standard errors, a rate table without a full
// model). `released_by` and `operator_name` name
// the people: the releasing key's name, the run's operator.
Result<CertificateContent> BuildCertificate(const StoredRun& run, const std::string& released_by);

std::string CertificateHtml(const CertificateContent& content);

// A4 pages; kInternal when cairo fails.
Result<std::string> CertificatePdf(const CertificateContent& content);

}  // namespace imucal
