"""The paper's differentiable logic network and the learner that trains it per effect cluster."""
