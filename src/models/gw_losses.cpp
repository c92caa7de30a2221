// GW losses (paper appendix "GW losses details"); gradients flow through every chained
// encoder and decoder, including both passes of the cycles.
#include "models/gw_losses.h"

#include <stdexcept>

#include "nn/losses.h"
#include "nn/ops.h"

namespace gwrl::models {

nn::Var latent_loss(const nn::Var& prediction, const nn::Var& target) {
  if (prediction.shape() != target.shape())
    throw std::invalid_argument("latent_loss: shapes " + prediction.shape_string() + " and " +
                                target.shape_string() + " differ");
  return nn::mse_loss(prediction, target);
}

std::vector<int> class_labels(const nn::Tensor& attrs, const AttrLayout& layout) {
  const int64_t n = attrs.dim(0), d = attrs.dim(1);
  std::vector<int> labels(size_t(n), 0);
  for (int64_t i = 0; i < n; ++i) {
    const float* row = attrs.data() + i * d;
    int best = 0;
    for (int c = 1; c < layout.classes; ++c)
      if (row[c] > row[best]) best = c;
    labels[size_t(i)] = best;
  }
  return labels;
}

nn::Var attr_loss(const nn::Var& prediction, const nn::Var& target, const AttrLayout& layout) {
  if (prediction.shape() != target.shape() || prediction.rank() != 2 ||
      prediction.dim(1) != layout.dim())
    throw std::invalid_argument("attr_loss: expected [N, " + std::to_string(layout.dim()) +
                                "] prediction and target, got " + prediction.shape_string() +
                                " and " + target.shape_string());
  if (layout.classes == 0) return latent_loss(prediction, target);
  const int64_t d = layout.dim();
  const nn::Var log_probs = nn::slice(prediction, 1, 0, layout.classes);
  const std::vector<int> labels = class_labels(target.value(), layout);
  const nn::Var nll = nn::nll_loss(log_probs, labels);
  const nn::Var mse = latent_loss(nn::slice(prediction, 1, layout.classes, d),
                                  nn::slice(target, 1, layout.classes, d));
  return nll + mse;
}

nn::Var contrastive_loss(const nn::Var& za, const nn::Var& zb, float scale) {
  if (za.shape() != zb.shape() || za.rank() != 2)
    throw std::invalid_argument("contrastive_loss: expected two [N, D] batches, got " +
                                za.shape_string() + " and " + zb.shape_string());
  return nn::clip_loss(nn::l2_normalize(za, 1), nn::l2_normalize(zb, 1), scale);
}

GwLosses gw_losses(const GwModel& gw, const GwBatch& batch, const GwCoefficients& k, bool all) {
  const AttrLayout& layout = gw.attr_layout();
  GwLosses out;
  const bool need_paired = all || k.translation > 0 || k.contrastive > 0;
  nn::Var total;
  auto accumulate = [&](const nn::Var& term, float coefficient) {
    if (coefficient == 0.0f) return;
    const nn::Var weighted = term * coefficient;
    total = total.defined() ? total + weighted : weighted;
  };
  if (need_paired) {
    const nn::Var v(batch.paired_v), a(batch.paired_attr);
    const nn::Var zv = gw.encode(Modality::kV, v), za = gw.encode(Modality::kAttr, a);
    if (all || k.translation > 0) {
      out.translation = (attr_loss(gw.decode_raw(Modality::kAttr, zv), a, layout) +
                         latent_loss(gw.decode_raw(Modality::kV, za), v)) *
                        0.5f;
      accumulate(out.translation, k.translation);
    }
    if (all || k.contrastive > 0) {
      out.contrastive = contrastive_loss(zv, za, gw.config().contrastive_scale);
      accumulate(out.contrastive, k.contrastive);
    }
  }
  if (all || k.demi_cycle > 0 || k.cycle > 0) {
    const nn::Var v(batch.v), a(batch.attr);
    const nn::Var zv = gw.encode(Modality::kV, v), za = gw.encode(Modality::kAttr, a);
    if (all || k.demi_cycle > 0) {
      out.demi_cycle = (latent_loss(gw.decode_raw(Modality::kV, zv), v) +
                        attr_loss(gw.decode_raw(Modality::kAttr, za), a, layout)) *
                       0.5f;
      accumulate(out.demi_cycle, k.demi_cycle);
    }
    if (all || k.cycle > 0) {
      const nn::Var v_via_attr =
          gw.decode_raw(Modality::kV, gw.encode(Modality::kAttr, gw.decode(Modality::kAttr, zv)));
      const nn::Var a_via_v =
          gw.decode_raw(Modality::kAttr, gw.encode(Modality::kV, gw.decode(Modality::kV, za)));
      out.cycle = (latent_loss(v_via_attr, v) + attr_loss(a_via_v, a, layout)) * 0.5f;
      accumulate(out.cycle, k.cycle);
    }
  }
  if (!total.defined()) throw std::invalid_argument("gw_losses: every coefficient is zero");
  out.total = total;
  return out;
}

}  // namespace gwrl::models
