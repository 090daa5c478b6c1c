(define (problem pullcube_undo_pull-problem)
 (:domain pullcube_inverse)
 (:objects
   cube - block
   src goal_ - pose
 )
 (:init
              (at_pose cube goal_)
              (can_pull cube src goal_)
              (gripper_open)
              (not_at_pose cube src)
              (tcp_near cube)
 )
 (:goal (and 
           (at_pose cube src)
           (gripper_open)
           (tcp_near cube)
           (not_at_pose cube goal_)
        )
 )
)
