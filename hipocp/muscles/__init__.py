"""Muscle physiology beyond ideal force generators: Hill-type muscles
(:mod:`~hipocp.muscles.hill`, curves in :mod:`~hipocp.muscles.curves`) and EMG processing and
tracking (:mod:`~hipocp.muscles.emg`); the Hill-versus-ideal and EMG walking studies
(:mod:`~hipocp.muscles.walking`, :mod:`~hipocp.muscles.tracking`; their measures in
:mod:`~hipocp.muscles.measures`)."""
