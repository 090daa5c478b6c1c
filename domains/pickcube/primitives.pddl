; Hand-written primitive schemas for PickCube; invman adds the extracted forward operator.
; put is place from a pose the object is held at: a cube held in the air is at that pose, and putting
; it down elsewhere ends that (never at the pose it is held at: opening the fingers in the air drops it);
; place puts down what pick took (the replanner's pick at "here").
(define (domain pickcube-primitives)
  (:requirements :strips :typing :negative-preconditions)
  (:types block pose)
  (:predicates (at_pose ?o - block ?p - pose) (gripper_open) (tcp_near ?o - block) (holding ?o - block))
  (:action pick
    :parameters (?o - block ?p - pose)
    :precondition (and (at_pose ?o ?p) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open))))
  (:action place
    :parameters (?o - block ?p - pose)
    :precondition (and (holding ?o))
    :effect (and (at_pose ?o ?p) (gripper_open) (tcp_near ?o) (not (holding ?o))))
  (:action put
    :parameters (?o - block ?from - pose ?to - pose)
    :precondition (and (holding ?o) (at_pose ?o ?from) (not (at_pose ?o ?to)))
    :effect (and (at_pose ?o ?to) (gripper_open) (tcp_near ?o) (not (holding ?o)) (not (at_pose ?o ?from)))))
