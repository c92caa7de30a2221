// The four Global Workspace losses of the paper's appendix "GW losses details" (after
// Devillers et al. 2023) and their weighted sum:
//   L_tr   = 1/2 [L_attr(d_attr(e_v(v)), a) + L_v(d_v(e_attr(a)), v)]            paired
//   L_cont = CLIP symmetric cross-entropy of L2-normalised e_v(v), e_attr(a)     paired
//   L_dcy  = 1/2 [L_v(d_v(e_v(v)), v) + L_attr(d_attr(e_attr(a)), a)]             unpaired
//   L_cy   = 1/2 [L_v(d_v(e_attr(d_attr(e_v(v)))), v)
//               + L_attr(d_attr(e_v(d_v(e_attr(a)))), a)]                        unpaired
//   L_GW   = alpha L_tr + beta L_cont + gamma L_dcy + theta L_cy
// L_v is the MSE between VAE latents; L_attr is NLL on the class block plus MSE on the
// continuous values (Simple Shapes) or MSE on everything (Factory).
#pragma once

#include <vector>

#include "models/gw.h"
#include "nn/autodiff.h"

namespace gwrl::models {

// MSE averaged over batch and dimensions.
nn::Var latent_loss(const nn::Var& prediction, const nn::Var& target);
// prediction as GwModel::decode_raw gives it ([log-probs | continuous]); target an
// attribute vector (one-hot class | continuous). NLL is averaged over the batch, MSE over
// batch and continuous dimensions.
nn::Var attr_loss(const nn::Var& prediction, const nn::Var& target, const AttrLayout& layout);
// CLIP loss: logits = scale * cos(za_i, zb_j); mean of the cross-entropies of rows and of
// columns against the diagonal.
nn::Var contrastive_loss(const nn::Var& za, const nn::Var& zb, float scale);
// The class index of each row's one-hot block (argmax).
std::vector<int> class_labels(const nn::Tensor& attrs, const AttrLayout& layout);

struct GwBatch {
  nn::Tensor paired_v, paired_attr;  // [B, v_dim], [B, attr_dim] of the same items (M)
  nn::Tensor v;                      // [B, v_dim] from U_v
  nn::Tensor attr;                   // [B, attr_dim] from U_attr
};

struct GwLosses {
  nn::Var total;  // the weighted sum that is optimised
  // Each term; undefined (not computed) when its coefficient is 0 and `all` was false.
  nn::Var translation, contrastive, demi_cycle, cycle;
};

// Computes the losses of one batch. Terms with a zero coefficient are skipped unless `all`.
GwLosses gw_losses(const GwModel& gw, const GwBatch& batch, const GwCoefficients& k,
                   bool all = false);

}  // namespace gwrl::models
