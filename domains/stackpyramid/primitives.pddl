; Hand-written primitive schemas for StackPyramid; invman adds the extracted forward operator (the
; composition of place_beside and stack_on_pair). A block can be taken only when it is clear: nothing
; rests on it. lift_off_pair takes a block off the two it bridges; pick_beside takes a block standing
; beside another; place puts a held block down at a pose; pick takes one from a pose.
(define (domain stackpyramid-primitives)
  (:requirements :strips :typing :negative-preconditions)
  (:types block pose)
  (:predicates (at_pose ?o - block ?p - pose) (on ?a - block ?b - block) (next_to ?a - block ?b - block)
               (clear ?o - block) (gripper_open) (tcp_near ?o - block) (holding ?o - block))
  (:action pick
    :parameters (?o - block ?p - pose)
    :precondition (and (at_pose ?o ?p) (clear ?o) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (not (at_pose ?o ?p)) (not (gripper_open))))
  (:action lift_off_pair
    :parameters (?o - block ?left - block ?right - block)
    :precondition (and (on ?o ?left) (on ?o ?right) (clear ?o) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (clear ?left) (clear ?right) (not (on ?o ?left)) (not (on ?o ?right))
                 (not (gripper_open))))
  (:action pick_beside
    :parameters (?o - block ?other - block)
    :precondition (and (next_to ?o ?other) (clear ?o) (gripper_open))
    :effect (and (holding ?o) (tcp_near ?o) (not (next_to ?o ?other)) (not (next_to ?other ?o)) (not (gripper_open))))
  (:action place
    :parameters (?o - block ?p - pose)
    :precondition (and (holding ?o))
    :effect (and (at_pose ?o ?p) (gripper_open) (tcp_near ?o) (not (holding ?o)))))
