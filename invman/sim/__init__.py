"""ManiSkill3 side: env factory, TCP controller, primitives, forward skills, executor, handoffs."""
