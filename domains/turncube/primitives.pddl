; Hand-written primitive schemas for TurnCube; invman adds the extracted forward operator.
; Nothing here turns the cube: oriented is a predicate only the forward skill changes.
(define (domain turncube-primitives)
  (:requirements :strips :typing :negative-preconditions)
  (:types block pose)
  (:predicates (at_pose ?o - block ?p - pose) (oriented ?o - block ?p - pose) (gripper_open) (tcp_near ?o - block)
               (holding ?o - block))
  (:action pick
    :parameters (?o - block ?p - pose)
    :precondition (and (at_pose ?o ?p) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open))))
  (:action place
    :parameters (?o - block ?p - pose)
    :precondition (and (holding ?o))
    :effect (and (at_pose ?o ?p) (gripper_open) (tcp_near ?o) (not (holding ?o)))))
