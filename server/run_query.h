// The SQL both engines share: the query that reads stored runs (the columns in the
// order each store's row reader, ReadRun, takes them, and their joins), and the
// columns that keep certificates.
#pragma once

#include <string>
#include <string_view>

#include "domain/store.h"

namespace imucal {

// SELECT ... FROM runs and what completes a stored run, then `where_and_order`
// (a WHERE clause with the engine's placeholders, ORDER BY, LIMIT).
inline std::string RunQuery(std::string_view where_and_order) {
  std::string q =
      "SELECT r.run_id, r.device, r.kind, r.mode, r.content_sha256, r.recorded_at, "
      "r.uploaded_at, r.status, r.reject_reason, r.operator, r.rig, r.notes, r.inputs, "
      "c.document, EXISTS (SELECT 1 FROM releases x WHERE x.run_id = r.run_id), k.number, "
      "k.issued_at, k.released_by, c.digest "
      "FROM runs r JOIN calibrations c ON c.run_id = r.run_id "
      "LEFT JOIN certificates k ON k.run_id = r.run_id ";
  q.append(where_and_order);
  return q;
}

// The certificates column that keeps a released run's certificate in `form`.
inline const char* CertificateColumn(CertificateForm form) {
  return form == CertificateForm::kPdf ? "pdf" : "html";
}

}  // namespace imucal
