; Hand-written primitive schemas for StackCube; invman adds the extracted forward operator.
; unstack lifts a block off the one it rests on; place puts a held block down at a pose. pick takes a
; block from a pose (the replanner's pick at "here").
(define (domain stackcube-primitives)
  (:requirements :strips :typing :negative-preconditions)
  (:types block pose)
  (:predicates (at_pose ?o - block ?p - pose) (on ?a - block ?b - block) (gripper_open) (tcp_near ?o - block)
               (holding ?o - block))
  (:action pick
    :parameters (?o - block ?p - pose)
    :precondition (and (at_pose ?o ?p) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open))))
  (:action unstack
    :parameters (?a - block ?b - block)
    :precondition (and (on ?a ?b) (gripper_open))
    :effect (and (holding ?a) (tcp_near ?a) (not (on ?a ?b)) (not (gripper_open))))
  (:action place
    :parameters (?o - block ?p - pose)
    :precondition (and (holding ?o))
    :effect (and (at_pose ?o ?p) (gripper_open) (tcp_near ?o) (not (holding ?o)))))
